//! The exported graph: `obs` [batch, obs_dim] -> (Sub mean, Div std) -> 3 x (Gemm, Elu) -> Gemm ->
//! `actions` [batch, action_dim], the MLP's raw output before the controller's clip and scales.

use controller::policy::{PolicyError, PolicyFile};
use prost::Message;

use super::metadata::contract_properties;
use super::proto::{
    ATTRIBUTE_FLOAT, ATTRIBUTE_INT, AttributeProto, DATA_TYPE_FLOAT, DimensionProto, GraphProto,
    ModelProto, NodeProto, OperatorSetIdProto, TensorProto, TensorShapeProto, TensorTypeProto,
    TypeProto, ValueInfoProto,
};

/// The ONNX IR version written (IR 8 goes with opset 17).
pub const IR_VERSION: i64 = 8;
/// The default-domain operator set the graph uses (Gemm, Elu, Sub, Div are all in it unchanged).
pub const OPSET_VERSION: i64 = 17;
/// The input's name.
pub const INPUT_NAME: &str = "obs";
/// The output's name.
pub const OUTPUT_NAME: &str = "actions";

/// An exported policy: the model and its serialised bytes.
#[derive(Clone, Debug)]
pub struct OnnxExport {
    /// The model.
    pub model: ModelProto,
    /// Its protobuf encoding, what an `.onnx` file holds.
    pub bytes: Vec<u8>,
}

/// Exports the policy file `policy_bytes` as an ONNX model; a file the controller refuses is refused
/// here with the controller's reason.
pub fn export_onnx(policy_bytes: &[u8]) -> Result<OnnxExport, PolicyError> {
    let file = PolicyFile::parse(policy_bytes)?;
    let header = *file.header();
    let mut params = vec![0.0f32; file.param_count()];
    file.read_params(&mut params)?;
    let dims = header.shape.dims();
    let (obs_dim, action_dim) = (dims[0], dims[dims.len() - 1]);

    let tensors =
        sim_core::policy_io::policy_tensors(&file, &params).ok_or(PolicyError::ShapeMismatch)?;
    let mut initializer = Vec::new();
    let mut node = Vec::new();
    let mut x = INPUT_NAME.to_string();
    if let Some((mean, std)) = &tensors.normaliser {
        initializer.push(tensor("obs_mean", &[obs_dim], mean));
        initializer.push(tensor("obs_std", &[obs_dim], std));
        node.push(op(
            "Sub",
            "normalise_sub",
            &[&x, "obs_mean"],
            "obs_centred",
            vec![],
        ));
        node.push(op(
            "Div",
            "normalise_div",
            &["obs_centred", "obs_std"],
            "obs_normalised",
            vec![],
        ));
        x = "obs_normalised".into();
    }
    let layers = tensors.layers.len();
    for (l, layer) in tensors.layers.iter().enumerate() {
        let (w, b) = (format!("layer{l}.weight"), format!("layer{l}.bias"));
        initializer.push(tensor(&w, &[layer.n_out, layer.n_in], &layer.weight));
        initializer.push(tensor(&b, &[layer.n_out], &layer.bias));
        let last = l + 1 == layers;
        let y = if last {
            OUTPUT_NAME.to_string()
        } else {
            format!("layer{l}.linear")
        };
        // Y = X W^T + b: PyTorch's nn.Linear, the weights row-major out x in.
        node.push(op(
            "Gemm",
            &format!("layer{l}.gemm"),
            &[&x, &w, &b],
            &y,
            vec![int_attr("transB", 1)],
        ));
        x = y;
        if !last {
            let h = format!("layer{l}.elu");
            node.push(op("Elu", &h, &[&x], &h, vec![float_attr("alpha", 1.0)]));
            x = h;
        }
    }
    let graph = GraphProto {
        node,
        name: format!("tqw_{}", super::metadata::kind_name(header.action_kind)),
        initializer,
        doc_string: "tqw policy: obs -> actions (the MLP's raw output; see the metadata)".into(),
        input: vec![value_info(INPUT_NAME, obs_dim)],
        output: vec![value_info(OUTPUT_NAME, action_dim)],
    };
    let model = ModelProto {
        ir_version: IR_VERSION,
        opset_import: vec![OperatorSetIdProto {
            domain: String::new(),
            version: OPSET_VERSION,
        }],
        producer_name: "tqw-train".into(),
        producer_version: env!("CARGO_PKG_VERSION").into(),
        domain: "tqw".into(),
        model_version: 1,
        doc_string: "A tqw locomotion policy exported from its postcard policy file.".into(),
        graph: Some(graph),
        metadata_props: contract_properties(&file),
    };
    let bytes = model.encode_to_vec();
    Ok(OnnxExport { model, bytes })
}

fn tensor(name: &str, dims: &[usize], values: &[f32]) -> TensorProto {
    TensorProto {
        dims: dims.iter().map(|&d| d as i64).collect(),
        data_type: DATA_TYPE_FLOAT,
        name: name.into(),
        raw_data: values.iter().flat_map(|v| v.to_le_bytes()).collect(),
        float_data: Vec::new(),
    }
}

fn op(
    op_type: &str,
    name: &str,
    inputs: &[&str],
    output: &str,
    attribute: Vec<AttributeProto>,
) -> NodeProto {
    NodeProto {
        input: inputs.iter().map(|s| s.to_string()).collect(),
        output: vec![output.into()],
        name: name.into(),
        op_type: op_type.into(),
        domain: String::new(),
        attribute,
    }
}

fn int_attr(name: &str, i: i64) -> AttributeProto {
    AttributeProto {
        name: name.into(),
        r#type: ATTRIBUTE_INT,
        f: 0.0,
        i,
        t: None,
    }
}

fn float_attr(name: &str, f: f32) -> AttributeProto {
    AttributeProto {
        name: name.into(),
        r#type: ATTRIBUTE_FLOAT,
        f,
        i: 0,
        t: None,
    }
}

/// A float tensor value of shape `[batch, width]`, the batch symbolic.
fn value_info(name: &str, width: usize) -> ValueInfoProto {
    ValueInfoProto {
        name: name.into(),
        r#type: Some(TypeProto {
            tensor_type: Some(TensorTypeProto {
                elem_type: DATA_TYPE_FLOAT,
                shape: Some(TensorShapeProto {
                    dim: vec![
                        DimensionProto {
                            dim_value: None,
                            dim_param: Some("batch".into()),
                        },
                        DimensionProto {
                            dim_value: Some(width as i64),
                            dim_param: None,
                        },
                    ],
                }),
            }),
        }),
    }
}
