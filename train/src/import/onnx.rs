//! The actor of an ONNX policy (`train import --onnx policy.onnx`), as Isaac Lab's exporter
//! (`export_policy_as_onnx`) and this project's `export-onnx` write one: one float input, a chain of
//! linear layers with an activation between each, and optionally the observation normaliser in
//! front of them, read without an ONNX runtime (`docs/design.md`, "Checkpoint import").
//!
//! What the chain may hold, node by node along the path from the input to the output:
//! - the normaliser: `Sub(x, mean)`, then `Div(x, d)` (`d` is the normaliser's `std + eps`);
//! - a linear layer: `Gemm(x, W, b)` (`transA` 0; `transB` 1 as PyTorch exports `nn.Linear`, or 0;
//!   `alpha` and `beta` folded into the weights), or `MatMul(x, W)` with `W` laid out `in x out`,
//!   followed by `Add(y, b)` for its bias;
//! - `Elu` with `alpha` 1 between the layers, the controller's activation; `Relu` and `Tanh` are
//!   recognised and refused (the controller's network is compiled with ELU);
//! - `Identity`, and `Flatten` of the `[batch, n]` input, which change nothing.
//!
//! Constants come from the initializers and from `Constant` nodes, and an `Add`, `Sub`, `Mul` or
//! `Div` of two constants is folded (an exporter that did not fold `std + eps` leaves one). Any other
//! node, or a second input, is an error that names it.

use std::collections::HashMap;
use std::path::Path;

use prost::Message;

use super::checkpoint::{Actor, LinearLayer};
use crate::TrainError;
use crate::onnx::proto::{
    ATTRIBUTE_FLOAT, ATTRIBUTE_INT, ATTRIBUTE_TENSOR, AttributeProto, DATA_TYPE_FLOAT, ModelProto,
    NodeProto, TensorProto,
};

/// A constant tensor: its values, row-major, and its shape.
#[derive(Clone, Debug, PartialEq)]
struct Constant {
    values: Vec<f32>,
    dims: Vec<usize>,
}

/// Where the walk along the chain has got to.
#[derive(Default)]
struct Chain {
    /// The value the next node must take as its data input.
    current: String,
    mean: Option<Vec<f32>>,
    divisor: Option<Vec<f32>>,
    layers: Vec<LinearLayer>,
    /// The last layer came from a `MatMul` and may take its bias from an `Add`.
    bias_open: bool,
    /// An activation follows the last layer.
    activated: bool,
}

/// Reads the actor of the ONNX model at `path` (the module doc says what it may hold).
pub fn read_onnx_actor(path: &Path) -> Result<Actor, TrainError> {
    let bytes = std::fs::read(path).map_err(TrainError::io(path))?;
    let model = ModelProto::decode(&bytes[..])
        .map_err(|e| TrainError::malformed(path, format!("not an ONNX model: {e}")))?;
    actor_of(&model).map_err(|e| TrainError::malformed(path, e))
}

/// The actor of `model`, or why it has none the controller can run.
pub fn actor_of(model: &ModelProto) -> Result<Actor, String> {
    let graph = model.graph.as_ref().ok_or("the model has no graph")?;
    let mut constants: HashMap<String, Constant> = HashMap::new();
    for t in &graph.initializer {
        constants.insert(t.name.clone(), constant(t)?);
    }
    let inputs: Vec<&str> = graph
        .input
        .iter()
        .map(|v| v.name.as_str())
        .filter(|n| !constants.contains_key(*n))
        .collect();
    let [input] = inputs[..] else {
        return Err(format!(
            "the graph has {} data inputs ({inputs:?}); a policy has one, the observation",
            inputs.len()
        ));
    };
    let [output] = &graph.output[..] else {
        return Err(format!(
            "the graph has {} outputs; a policy has one, the action",
            graph.output.len()
        ));
    };
    let mut chain = Chain {
        current: input.to_string(),
        ..Chain::default()
    };
    for node in &graph.node {
        step(node, &mut constants, &mut chain)?;
    }
    if chain.current != output.name {
        return Err(format!(
            "the chain from {input:?} ends at {:?}, not at the output {:?}",
            chain.current, output.name
        ));
    }
    if chain.layers.is_empty() {
        return Err("the graph has no linear layer".into());
    }
    if chain.activated {
        return Err(
            "an activation follows the last linear layer; the controller's does not".into(),
        );
    }
    let normaliser = match (chain.mean, chain.divisor) {
        (Some(mean), Some(divisor)) => Some((mean, divisor)),
        (None, None) => None,
        _ => return Err("the normaliser has a Sub without a Div, or a Div without a Sub".into()),
    };
    if let Some((mean, _)) = &normaliser
        && mean.len() != chain.layers[0].inputs
    {
        return Err(format!(
            "the normaliser has {} entries, the first layer takes {}",
            mean.len(),
            chain.layers[0].inputs
        ));
    }
    Ok(Actor {
        layers: chain.layers,
        normaliser,
    })
}

/// One node: folded if all its inputs are constants, else the chain's next step.
fn step(
    node: &NodeProto,
    constants: &mut HashMap<String, Constant>,
    chain: &mut Chain,
) -> Result<(), String> {
    let name = if node.name.is_empty() {
        node.op_type.clone()
    } else {
        format!("{} ({})", node.name, node.op_type)
    };
    let [out] = &node.output[..] else {
        return Err(format!("node {name} has {} outputs", node.output.len()));
    };
    if node.op_type == "Constant" {
        let value = attribute(node, "value")
            .filter(|a| a.r#type == ATTRIBUTE_TENSOR)
            .and_then(|a| a.t.as_ref())
            .ok_or_else(|| format!("node {name} has no tensor value"))?;
        constants.insert(out.clone(), constant(value)?);
        return Ok(());
    }
    let known: Vec<Option<&Constant>> = node.input.iter().map(|i| constants.get(i)).collect();
    if !known.is_empty() && known.iter().all(Option::is_some) {
        let args: Vec<&Constant> = known.into_iter().flatten().collect();
        let folded = fold(&node.op_type, &args).ok_or_else(|| {
            format!("node {name}: constants in an operation the importer does not fold")
        })?;
        constants.insert(out.clone(), folded);
        return Ok(());
    }
    let data_at = node.input.iter().position(|i| *i == chain.current);
    let others: Vec<&String> = node
        .input
        .iter()
        .filter(|i| **i != chain.current && !i.is_empty())
        .collect();
    if data_at.is_none() || others.iter().any(|i| !constants.contains_key(*i)) {
        return Err(format!(
            "node {name} takes {:?}; the chain is at {:?} and a policy's other inputs are constants",
            node.input, chain.current
        ));
    }
    let arg = |k: usize| -> Result<&Constant, String> {
        node.input
            .get(k)
            .and_then(|i| constants.get(i))
            .ok_or_else(|| format!("node {name} lacks its input {k} as a constant"))
    };
    let first_layer_open = chain.layers.is_empty();
    match node.op_type.as_str() {
        "Sub" if first_layer_open && chain.mean.is_none() && data_at == Some(0) => {
            chain.mean = Some(arg(1)?.values.clone());
        }
        "Div" if first_layer_open && chain.divisor.is_none() && data_at == Some(0) => {
            let d = &arg(1)?.values;
            if d.iter().any(|v| !(v.is_finite() && *v > 0.0)) {
                return Err(format!(
                    "node {name} divides by a value that is not positive"
                ));
            }
            chain.divisor = Some(d.clone());
        }
        "Gemm" if data_at == Some(0) => {
            if int(node, "transA", 0) != 0 {
                return Err(format!("node {name} transposes its input (transA)"));
            }
            let (alpha, beta) = (float(node, "alpha", 1.0), float(node, "beta", 1.0));
            let w = arg(1)?;
            let [a, b] = w.dims[..] else {
                return Err(format!("node {name}: weights of shape {:?}", w.dims));
            };
            let (n_out, n_in, row_major) = if int(node, "transB", 0) == 1 {
                (a, b, w.values.clone())
            } else {
                (b, a, transposed(&w.values, a, b))
            };
            let bias = if node.input.len() > 2 && !node.input[2].is_empty() {
                arg(2)?.values.iter().map(|v| beta * v).collect()
            } else {
                vec![0.0; n_out]
            };
            let weight = row_major.iter().map(|v| alpha * v).collect();
            push_layer(chain, &name, weight, bias, n_in, n_out)?;
        }
        "MatMul" if data_at == Some(0) => {
            let w = arg(1)?;
            let [n_in, n_out] = w.dims[..] else {
                return Err(format!("node {name}: weights of shape {:?}", w.dims));
            };
            let weight = transposed(&w.values, n_in, n_out);
            push_layer(chain, &name, weight, vec![0.0; n_out], n_in, n_out)?;
            chain.bias_open = true;
        }
        "Add" if chain.bias_open => {
            let b = &arg(1 - data_at.unwrap_or(0))?.values;
            let layer = chain.layers.last_mut().ok_or("an Add without a layer")?;
            if b.len() != layer.outputs {
                return Err(format!(
                    "node {name}: a bias of {} for a layer of {} outputs",
                    b.len(),
                    layer.outputs
                ));
            }
            layer.bias = b.clone();
            chain.bias_open = false;
        }
        "Elu" if !chain.layers.is_empty() && !chain.activated => {
            let alpha = float(node, "alpha", 1.0);
            if alpha != 1.0 {
                return Err(format!(
                    "node {name}: ELU with alpha {alpha}; the controller's has 1"
                ));
            }
            chain.activated = true;
            chain.bias_open = false;
        }
        "Relu" | "Tanh" | "Sigmoid" | "LeakyRelu" | "Selu" => {
            return Err(format!(
                "node {name}: the controller's network is compiled with ELU activations"
            ));
        }
        "Identity" | "Flatten" => {}
        _ => {
            return Err(format!(
                "node {name}: not part of a policy the importer reads (Sub and Div for the \
                 normaliser, Gemm or MatMul and Add, Elu)"
            ));
        }
    }
    chain.current = out.clone();
    Ok(())
}

/// Appends a layer to the chain after checking that it takes what the one before gives, and that
/// an activation lies between them.
fn push_layer(
    chain: &mut Chain,
    name: &str,
    weight: Vec<f32>,
    bias: Vec<f32>,
    inputs: usize,
    outputs: usize,
) -> Result<(), String> {
    if let Some(last) = chain.layers.last() {
        if !chain.activated {
            return Err(format!(
                "node {name}: two linear layers without an activation between them"
            ));
        }
        if last.outputs != inputs {
            return Err(format!(
                "node {name} takes {inputs} inputs, the layer before gives {}",
                last.outputs
            ));
        }
    }
    if bias.len() != outputs || weight.len() != inputs * outputs {
        return Err(format!(
            "node {name}: a bias of {} for {outputs} outputs",
            bias.len()
        ));
    }
    chain.layers.push(LinearLayer {
        weight,
        bias,
        inputs,
        outputs,
    });
    chain.activated = false;
    chain.bias_open = false;
    Ok(())
}

/// `values` (`rows x cols`, row-major) transposed.
fn transposed(values: &[f32], rows: usize, cols: usize) -> Vec<f32> {
    let mut out = vec![0.0; values.len()];
    for r in 0..rows {
        for c in 0..cols {
            out[c * rows + r] = values[r * cols + c];
        }
    }
    out
}

/// An elementwise operation on two constants of the same size, or of which one is a scalar.
fn fold(op: &str, args: &[&Constant]) -> Option<Constant> {
    let f: fn(f32, f32) -> f32 = match op {
        "Add" => |a, b| a + b,
        "Sub" => |a, b| a - b,
        "Mul" => |a, b| a * b,
        "Div" => |a, b| a / b,
        "Identity" => return args.first().map(|c| (*c).clone()),
        _ => return None,
    };
    let [a, b] = args else { return None };
    let (big, n) = if a.values.len() >= b.values.len() {
        (a, a.values.len())
    } else {
        (b, b.values.len())
    };
    fn at(c: &Constant, k: usize) -> Option<f32> {
        c.values
            .get(if c.values.len() == 1 { 0 } else { k })
            .copied()
    }
    let values: Option<Vec<f32>> = (0..n).map(|k| Some(f(at(a, k)?, at(b, k)?))).collect();
    Some(Constant {
        values: values?,
        dims: big.dims.clone(),
    })
}

/// A float tensor's values, from `raw_data` or `float_data`.
fn constant(t: &TensorProto) -> Result<Constant, String> {
    if t.data_type != DATA_TYPE_FLOAT {
        return Err(format!(
            "tensor {:?} has data type {}; the importer reads float32 (1)",
            t.name, t.data_type
        ));
    }
    let dims: Vec<usize> = t.dims.iter().map(|&d| d.max(0) as usize).collect();
    let values: Vec<f32> = if t.raw_data.is_empty() {
        t.float_data.clone()
    } else {
        t.raw_data
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect()
    };
    let n: usize = dims.iter().product();
    if values.len() != n {
        return Err(format!(
            "tensor {:?} has {} values for its shape {dims:?}",
            t.name,
            values.len()
        ));
    }
    Ok(Constant { values, dims })
}

fn attribute<'n>(node: &'n NodeProto, name: &str) -> Option<&'n AttributeProto> {
    node.attribute.iter().find(|a| a.name == name)
}

fn int(node: &NodeProto, name: &str, default: i64) -> i64 {
    attribute(node, name)
        .filter(|a| a.r#type == ATTRIBUTE_INT)
        .map_or(default, |a| a.i)
}

fn float(node: &NodeProto, name: &str, default: f32) -> f32 {
    attribute(node, name)
        .filter(|a| a.r#type == ATTRIBUTE_FLOAT)
        .map_or(default, |a| a.f)
}
