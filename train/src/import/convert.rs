//! The conversion: the checkpoint's actor permuted and scaled into the controller's observation and
//! action order, written as a policy file; and the parity report against a forward pass over the
//! checkpoint's own tensors.

use super::ImportError;
use controller::layout::MAX_ACTION_DIM;
use controller::policy::{
    NetworkShape, Policy, PolicyFile, PolicyHeader, encode_policy, encoded_len, pack_linear,
};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::checkpoint::Actor;
use super::layout::CheckedLayout;

/// An imported policy file.
#[derive(Clone, Debug)]
pub struct Imported {
    /// The policy file's bytes.
    pub bytes: Vec<u8>,
}

/// Converts `actor` by `layout` into a policy file, or says why it cannot: the actor's sizes must be
/// the controller's compiled network for the kind, and its observation size the layout's.
pub fn import_actor(actor: &Actor, layout: &CheckedLayout) -> Result<Imported, ImportError> {
    let kind = layout.kind;
    let want = NetworkShape::for_kind(kind).dims();
    let got: Vec<usize> = std::iter::once(actor.layers[0].inputs)
        .chain(actor.layers.iter().map(|l| l.outputs))
        .collect();
    if got != want {
        return Err(ImportError::Shape(format!(
            "the actor's sizes are {got:?}; the controller compiles {want:?} for the {kind:?} policy"
        )));
    }
    let n = want[0];
    if layout.obs_from.len() != n {
        return Err(ImportError::Shape(format!(
            "the layout lists {} observation entries, the actor takes {n}",
            layout.obs_from.len()
        )));
    }
    let mut params = Vec::new();
    // The normaliser in the controller's order: (s x - mu) / (sigma + eps) = (x - mu / s) /
    // ((sigma + eps) / s).
    if let Some((mu, sigma)) = &actor.normaliser {
        let (mut mean, mut std) = (vec![0.0f32; n], vec![1.0f32; n]);
        for (j, &(i, s)) in layout.obs_from.iter().enumerate() {
            mean[i] = mu[j] / s;
            std[i] = (sigma[j] + layout.normaliser_eps) / s;
        }
        params.extend(mean);
        params.extend(std);
    }
    let last = actor.layers.len() - 1;
    for (l, layer) in actor.layers.iter().enumerate() {
        let (w, b, n_in, n_out) = (&layer.weight, &layer.bias, layer.inputs, layer.outputs);
        let mut row_major = w.clone();
        let mut bias = b.clone();
        if l == 0 {
            // Columns into the controller's order; without a normaliser the scale goes in the weights.
            let scale_in_weights = actor.normaliser.is_none();
            for o in 0..n_out {
                for (j, &(i, s)) in layout.obs_from.iter().enumerate() {
                    let v = w[o * n_in + j];
                    row_major[o * n_in + i] = if scale_in_weights { v * s } else { v };
                }
            }
        }
        if l == last {
            let a = layout.action_scale;
            let src = row_major.clone();
            for (j, &k) in layout.action_to.iter().enumerate() {
                for i in 0..n_in {
                    row_major[k * n_in + i] = a * src[j * n_in + i];
                }
                bias[k] = a * b[j];
            }
        }
        let mut packed = vec![0.0; n_in * n_out];
        if !pack_linear(&row_major, n_in, n_out, &mut packed) {
            return Err(ImportError::Shape(format!(
                "layer {l}: {n_in} x {n_out} weights do not pack"
            )));
        }
        params.extend(packed);
        params.extend(bias);
    }
    let header = PolicyHeader::for_kind(kind, actor.normaliser.is_some());
    let mut bytes = vec![0u8; encoded_len(&header).map_err(ImportError::Policy)?];
    let len = encode_policy(&header, &params, &mut bytes).map_err(ImportError::Policy)?;
    bytes.truncate(len);
    PolicyFile::parse(&bytes).map_err(ImportError::Policy)?;
    Ok(Imported { bytes })
}

/// The imported policy against the checkpoint's own tensors.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct ParityReport {
    /// Observations compared.
    pub observations: usize,
    /// The largest |imported - checkpoint| over every action, in controller units.
    pub max_abs_error: f64,
    /// The largest |checkpoint action| seen, for scale.
    pub max_output: f64,
}

/// An f64 forward pass over the checkpoint's tensors on a checkpoint-order observation, as rsl_rl
/// runs its actor: `(x - mean) / (std + eps)`, then Linear and ELU layers.
fn checkpoint_forward(actor: &Actor, eps: f32, obs: &[f64]) -> Vec<f64> {
    let x: Vec<f64> = match &actor.normaliser {
        Some((mu, sigma)) => obs
            .iter()
            .zip(mu.iter().zip(sigma))
            .map(|(v, (m, s))| (v - f64::from(*m)) / (f64::from(*s) + f64::from(eps)))
            .collect(),
        None => obs.to_vec(),
    };
    let layers: Vec<(&[f32], &[f32])> = actor
        .layers
        .iter()
        .map(|l| (&l.weight[..], &l.bias[..]))
        .collect();
    crate::reference::elu_mlp_f64(&layers, x)
}

/// Runs the imported policy `imported` and the checkpoint's own forward pass on `n` seeded
/// observations (every controller entry uniform in [-1, 1], the checkpoint's built from them by the
/// layout) and reports the largest gap.
pub fn parity(
    actor: &Actor,
    layout: &CheckedLayout,
    imported: &Imported,
    n: usize,
    seed: u64,
) -> ParityReport {
    let file = PolicyFile::parse(&imported.bytes).expect("checked at import");
    let mut params = vec![0.0; file.param_count()];
    file.read_params(&mut params).expect("checked at import");
    let policy = Policy::new(&file, &params).expect("checked at import");
    let dim = layout.obs_from.len();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut report = ParityReport {
        observations: n,
        max_abs_error: 0.0,
        max_output: 0.0,
    };
    for _ in 0..n {
        let x: Vec<f32> = (0..dim).map(|_| rng.random_range(-1.0f32..1.0)).collect();
        let x_ckpt: Vec<f64> = layout
            .obs_from
            .iter()
            .map(|&(i, s)| f64::from(s) * f64::from(x[i]))
            .collect();
        let y_ckpt = checkpoint_forward(actor, layout.normaliser_eps, &x_ckpt);
        let mut y = [0.0f32; MAX_ACTION_DIM];
        let _ = policy.infer(&x, &mut y);
        for (j, &k) in layout.action_to.iter().enumerate() {
            let want = f64::from(layout.action_scale) * y_ckpt[j];
            report.max_abs_error = report.max_abs_error.max((f64::from(y[k]) - want).abs());
            report.max_output = report.max_output.max(want.abs());
        }
    }
    report
}
