//! The actor of an rsl_rl checkpoint, in either of the two layouts rsl_rl has saved:
//! - `actor_state_dict` with `mlp.N.weight` / `mlp.N.bias` and `obs_normalizer._mean` / `_std`
//!   (rsl_rl's `MLPModel`, as rsl-rl-lib 6.1 saves it);
//! - `model_state_dict` with `actor.N.weight` / `actor.N.bias` and `actor_obs_normalizer._mean` /
//!   `_std` (the `ActorCritic` of the earlier releases, which Isaac Lab's rsl_rl runner writes).
//!
//! The layers are an `nn.Sequential` of Linear and activation layers; the normaliser (rsl_rl's
//! empirical normalisation) is optional.

use std::path::Path;

use pytorch_reader::{DType, PytorchReader};

use crate::TrainError;

/// One linear layer as the checkpoint holds it.
#[derive(Clone, Debug, PartialEq)]
pub struct LinearLayer {
    /// The weights, row-major `outputs x inputs` (PyTorch's `nn.Linear.weight`).
    pub weight: Vec<f32>,
    /// The biases.
    pub bias: Vec<f32>,
    /// Input size.
    pub inputs: usize,
    /// Output size.
    pub outputs: usize,
}

/// The actor's layers as the checkpoint holds them.
#[derive(Clone, Debug, PartialEq)]
pub struct Actor {
    /// The linear layers, input first (an ELU between each).
    pub layers: Vec<LinearLayer>,
    /// The observation normaliser's mean and standard deviation, in the checkpoint's order.
    pub normaliser: Option<(Vec<f32>, Vec<f32>)>,
}

fn floats(
    reader: &PytorchReader,
    path: &Path,
    name: &str,
) -> Result<(Vec<f32>, Vec<usize>), TrainError> {
    let t = reader
        .get(name)
        .ok_or_else(|| TrainError::malformed(path, format!("no tensor {name}")))?;
    if t.dtype() != DType::F32 {
        return Err(TrainError::malformed(
            path,
            format!("{name} is {:?}, not float32", t.dtype()),
        ));
    }
    let bytes = t.read().map_err(|e| TrainError::malformed(path, e))?;
    let values = bytes
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect();
    Ok((values, t.shape().to_vec()))
}

/// Where one of rsl_rl's checkpoint layouts keeps the actor.
struct Layout {
    /// The checkpoint's entry that holds the actor's tensors.
    state_dict: &'static str,
    /// The prefix of the linear layers' `N.weight` / `N.bias`.
    layers: &'static str,
    /// The prefix of the normaliser's `_mean` / `_std`.
    normaliser: &'static str,
}

/// The layouts, newest first.
const LAYOUTS: [Layout; 2] = [
    Layout {
        state_dict: "actor_state_dict",
        layers: "mlp.",
        normaliser: "obs_normalizer.",
    },
    Layout {
        state_dict: "model_state_dict",
        layers: "actor.",
        normaliser: "actor_obs_normalizer.",
    },
];

/// Reads the actor of the checkpoint at `path`, in whichever of rsl_rl's layouts it is (the module
/// doc). Its linear layers are `{prefix}{0, 2, 4, ...}` (an activation between each); a missing
/// tensor, a shape that does not chain, or a type other than float32 is an error that names it.
pub fn read_actor(path: &Path) -> Result<Actor, TrainError> {
    let mut last_error = None;
    for layout in &LAYOUTS {
        match PytorchReader::with_top_level_key(path, layout.state_dict) {
            Ok(reader) => return read_layout(&reader, path, layout),
            Err(e) => last_error = Some(e),
        }
    }
    if super::torchscript::is_torchscript(path) {
        return Err(TrainError::malformed(
            path,
            "a TorchScript export (Isaac Lab's exported/policy.pt), not a checkpoint: import it \
             with --torchscript",
        ));
    }
    Err(TrainError::malformed(
        path,
        format!(
            "neither actor_state_dict nor model_state_dict ({})",
            last_error.map_or_else(String::new, |e| e.to_string())
        ),
    ))
}

fn read_layout(reader: &PytorchReader, path: &Path, layout: &Layout) -> Result<Actor, TrainError> {
    let prefix = layout.layers;
    let mut indices: Vec<usize> = reader
        .keys()
        .iter()
        .filter_map(|k| {
            k.strip_prefix(prefix)?
                .strip_suffix(".weight")?
                .parse()
                .ok()
        })
        .collect();
    indices.sort_unstable();
    if indices.is_empty() {
        return Err(TrainError::malformed(
            path,
            format!("no {prefix}N.weight tensors in {}", layout.state_dict),
        ));
    }
    let mut layers = Vec::new();
    for (l, &i) in indices.iter().enumerate() {
        let (w, w_shape) = floats(reader, path, &format!("{prefix}{i}.weight"))?;
        let (b, b_shape) = floats(reader, path, &format!("{prefix}{i}.bias"))?;
        let [n_out, n_in] = w_shape[..] else {
            return Err(TrainError::malformed(
                path,
                format!("{prefix}{i}.weight has shape {w_shape:?}, not [out, in]"),
            ));
        };
        if b_shape != [n_out] {
            return Err(TrainError::malformed(
                path,
                format!("{prefix}{i}.bias has shape {b_shape:?}, not [{n_out}]"),
            ));
        }
        if let Some(LinearLayer {
            outputs: prev_out, ..
        }) = layers.last()
            && *prev_out != n_in
        {
            return Err(TrainError::malformed(
                path,
                format!("actor layer {l} takes {n_in} inputs, the one before gives {prev_out}"),
            ));
        }
        layers.push(LinearLayer {
            weight: w,
            bias: b,
            inputs: n_in,
            outputs: n_out,
        });
    }
    let (mean_key, std_key) = (
        format!("{}_mean", layout.normaliser),
        format!("{}_std", layout.normaliser),
    );
    let normaliser = match (reader.get(&mean_key), reader.get(&std_key)) {
        (Some(_), Some(_)) => {
            let (mean, _) = floats(reader, path, &mean_key)?;
            let (std, _) = floats(reader, path, &std_key)?;
            let n_in = layers[0].inputs;
            if mean.len() != n_in || std.len() != n_in {
                return Err(TrainError::malformed(
                    path,
                    format!(
                        "the normaliser has {} entries, the actor takes {n_in}",
                        mean.len()
                    ),
                ));
            }
            Some((mean, std))
        }
        (None, None) => None,
        _ => {
            return Err(TrainError::malformed(
                path,
                format!("{}* has _mean or _std but not both", layout.normaliser),
            ));
        }
    };
    Ok(Actor { layers, normaliser })
}
