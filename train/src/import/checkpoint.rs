//! The actor of an rsl_rl checkpoint: `model_state_dict`'s `actor.N.weight` / `actor.N.bias` (an
//! `nn.Sequential` of Linear and activation layers) and, if present, `actor_obs_normalizer._mean` /
//! `_std` (rsl_rl's empirical normalisation).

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

/// Reads the actor of the checkpoint at `path`. Its linear layers are `actor.{0, 2, 4, ...}` as
/// rsl_rl's `ActorCritic` numbers them (an activation between each); a missing tensor, a shape
/// that does not chain, or a type other than float32 is an error that names it.
pub fn read_actor(path: &Path) -> Result<Actor, TrainError> {
    let reader = PytorchReader::with_top_level_key(path, "model_state_dict")
        .map_err(|e| TrainError::malformed(path, e))?;
    let mut indices: Vec<usize> = reader
        .keys()
        .iter()
        .filter_map(|k| {
            k.strip_prefix("actor.")?
                .strip_suffix(".weight")?
                .parse()
                .ok()
        })
        .collect();
    indices.sort_unstable();
    if indices.is_empty() {
        return Err(TrainError::malformed(
            path,
            "no actor.N.weight tensors in model_state_dict",
        ));
    }
    let mut layers = Vec::new();
    for (l, &i) in indices.iter().enumerate() {
        let (w, w_shape) = floats(&reader, path, &format!("actor.{i}.weight"))?;
        let (b, b_shape) = floats(&reader, path, &format!("actor.{i}.bias"))?;
        let [n_out, n_in] = w_shape[..] else {
            return Err(TrainError::malformed(
                path,
                format!("actor.{i}.weight has shape {w_shape:?}, not [out, in]"),
            ));
        };
        if b_shape != [n_out] {
            return Err(TrainError::malformed(
                path,
                format!("actor.{i}.bias has shape {b_shape:?}, not [{n_out}]"),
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
    let normaliser = match (
        reader.get("actor_obs_normalizer._mean"),
        reader.get("actor_obs_normalizer._std"),
    ) {
        (Some(_), Some(_)) => {
            let (mean, _) = floats(&reader, path, "actor_obs_normalizer._mean")?;
            let (std, _) = floats(&reader, path, "actor_obs_normalizer._std")?;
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
                "actor_obs_normalizer has _mean or _std but not both",
            ));
        }
    };
    Ok(Actor { layers, normaliser })
}
