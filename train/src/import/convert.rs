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
use sim_core::robot::RobotModel;

use super::checkpoint::Actor;
use super::layout::{CheckedLayout, ObsSource};

/// An imported policy file.
#[derive(Clone, Debug)]
pub struct Imported {
    /// The policy file's bytes.
    pub bytes: Vec<u8>,
}

/// Converts `actor` by `layout` into a policy file, or says why it cannot: the actor's hidden and
/// output sizes must be the controller's compiled network for the kind, and its input size the
/// layout's.
///
/// The first layer takes the controller's observation: each checkpoint column moves to the
/// controller input that feeds it, times its scale, and what the scale and offset leave constant
/// (an offset, a held input) goes into the bias, through the normaliser when there is one. A
/// controller input no checkpoint column takes (an unused term) gets a zero column. The last layer's
/// rows move to the controller's action order, times the action scale, plus the action offset.
pub fn import_actor(actor: &Actor, layout: &CheckedLayout) -> Result<Imported, ImportError> {
    let kind = layout.kind;
    let want = NetworkShape::for_kind(kind).dims();
    let got: Vec<usize> = std::iter::once(actor.layers[0].inputs)
        .chain(actor.layers.iter().map(|l| l.outputs))
        .collect();
    if got[1..] != want[1..] {
        return Err(ImportError::Shape(format!(
            "the actor's sizes are {got:?}; the controller compiles {want:?} for the {kind:?} \
             policy (the input size may differ: the layout maps it)"
        )));
    }
    let n = want[0];
    let n_ckpt = got[0];
    if layout.obs_from.len() != n_ckpt {
        return Err(ImportError::Shape(format!(
            "the layout lists {} observation inputs, the actor takes {n_ckpt}",
            layout.obs_from.len()
        )));
    }
    let mut params = Vec::new();
    // The checkpoint's input j as the first layer sees it: `gain x controller input + constant`.
    // With the normaliser, z = (s x + o - mu) / (sigma + eps) = sign(s) (x - (mu - o) / s) /
    // ((sigma + eps) / |s|): the controller's normaliser takes the scale and offset, the weights the
    // sign (a joint turning the other way), and a held input is a constant.
    let mut column_gain = vec![0.0f32; n_ckpt];
    let mut column_constant = vec![0.0f32; n_ckpt];
    if let Some((mu, sigma)) = &actor.normaliser {
        let (mut mean, mut std) = (vec![0.0f32; n], vec![1.0f32; n]);
        for (j, source) in layout.obs_from.iter().enumerate() {
            let divisor = sigma[j] + layout.normaliser_eps;
            match source {
                ObsSource::Controller {
                    index,
                    scale,
                    offset,
                } => {
                    mean[*index] = (mu[j] - offset) / scale;
                    std[*index] = divisor / scale.abs();
                    column_gain[j] = scale.signum();
                }
                ObsSource::Held { value, .. } => column_constant[j] = (value - mu[j]) / divisor,
            }
        }
        params.extend(mean);
        params.extend(std);
    } else {
        for (j, source) in layout.obs_from.iter().enumerate() {
            match source {
                ObsSource::Controller { scale, offset, .. } => {
                    column_gain[j] = *scale;
                    column_constant[j] = *offset;
                }
                ObsSource::Held { value, .. } => column_constant[j] = *value,
            }
        }
    }
    let last = actor.layers.len() - 1;
    for (l, layer) in actor.layers.iter().enumerate() {
        let (w, n_ckpt_in, n_out) = (&layer.weight, layer.inputs, layer.outputs);
        let (mut row_major, mut bias, n_in) = (w.clone(), layer.bias.clone(), layer.inputs);
        let n_in = if l == 0 {
            row_major = vec![0.0; n_out * n];
            for o in 0..n_out {
                let mut constant = f64::from(bias[o]);
                for (j, source) in layout.obs_from.iter().enumerate() {
                    let v = w[o * n_ckpt_in + j];
                    if let ObsSource::Controller { index, .. } = source {
                        row_major[o * n + index] = v * column_gain[j];
                    }
                    constant += f64::from(v) * f64::from(column_constant[j]);
                }
                bias[o] = constant as f32;
            }
            n
        } else {
            n_in
        };
        if l == last {
            let (src, src_bias) = (row_major.clone(), bias.clone());
            for (j, t) in layout.action_to.iter().enumerate() {
                for i in 0..n_in {
                    row_major[t.index * n_in + i] = t.scale * src[j * n_in + i];
                }
                bias[t.index] = t.scale * src_bias[j] + t.offset;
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
    /// The largest |imported - checkpoint| / max(1, |checkpoint|) over every action.
    pub max_relative_error: f64,
    /// The same measure for a plain f32 pass over the checkpoint's own tensors in its own order: how
    /// far float32 arithmetic alone strays on this network and these observations.
    pub f32_pass_relative_error: f64,
    /// The checkpoint inputs the controller does not produce, held at a value: `label = value`.
    pub held_inputs: Vec<String>,
    /// The controller terms the checkpoint does not take.
    pub unused_terms: Vec<String>,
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
    crate::reference::elu_mlp_f64(&layer_slices(actor), x)
}

/// The actor's layers as `(weights, biases)` slices, input first.
fn layer_slices(actor: &Actor) -> Vec<(&[f32], &[f32])> {
    actor
        .layers
        .iter()
        .map(|l| (&l.weight[..], &l.bias[..]))
        .collect()
}

/// [`checkpoint_forward`] in f32 (the normaliser too).
fn checkpoint_forward_f32(actor: &Actor, eps: f32, obs: &[f64]) -> Vec<f32> {
    let x: Vec<f32> = match &actor.normaliser {
        Some((mu, sigma)) => obs
            .iter()
            .zip(mu.iter().zip(sigma))
            .map(|(v, (m, s))| (*v as f32 - m) / (s + eps))
            .collect(),
        None => obs.iter().map(|v| *v as f32).collect(),
    };
    crate::reference::elu_mlp_f32(&layer_slices(actor), x)
}

/// Runs the imported policy `imported` and the checkpoint's own forward pass on `n` seeded
/// observations (every controller entry uniform in [-1, 1], the checkpoint's built from them by the
/// layout, held inputs at their values) and reports the largest gap.
pub fn parity(
    actor: &Actor,
    layout: &CheckedLayout,
    imported: &Imported,
    n: usize,
    seed: u64,
) -> ParityReport {
    let dim = layout.kind.obs_dim();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let observations: Vec<Vec<f32>> = (0..n)
        .map(|_| (0..dim).map(|_| rng.random_range(-1.0f32..1.0)).collect())
        .collect();
    compare(actor, layout, imported, &observations)
}

/// The same comparison on the observations the imported policy meets in the simulator: `envs`
/// environments per mode it runs in (a student both, a teacher its own), each spread over the
/// curriculum levels with noise and the passenger randomised as in `train eval`, the imported policy
/// driving for `ticks` ticks (an environment that falls starts again). A policy that falls at once
/// still gives its first states, which are the ones a robot would see.
pub fn closed_loop_parity(
    model: &RobotModel,
    actor: &Actor,
    layout: &CheckedLayout,
    imported: &Imported,
    envs: usize,
    ticks: usize,
    seed: u64,
) -> ParityReport {
    let file = PolicyFile::parse(&imported.bytes).expect("checked at import");
    let mut params = vec![0.0; file.param_count()];
    file.read_params(&mut params).expect("checked at import");
    let policy = Policy::new(&file, &params).expect("checked at import");
    debug_assert_eq!(policy.kind(), layout.kind);
    let observations = crate::eval::closed_loop_observations(model, &policy, envs, ticks, seed);
    compare(actor, layout, imported, &observations)
}

/// The imported policy against the checkpoint's own forward pass on `observations` (the
/// controller's order; the checkpoint's built from them by the layout).
fn compare(
    actor: &Actor,
    layout: &CheckedLayout,
    imported: &Imported,
    observations: &[Vec<f32>],
) -> ParityReport {
    let file = PolicyFile::parse(&imported.bytes).expect("checked at import");
    let mut params = vec![0.0; file.param_count()];
    file.read_params(&mut params).expect("checked at import");
    let policy = Policy::new(&file, &params).expect("checked at import");
    let mut report = ParityReport {
        observations: observations.len(),
        max_abs_error: 0.0,
        max_output: 0.0,
        max_relative_error: 0.0,
        f32_pass_relative_error: 0.0,
        held_inputs: layout
            .held_inputs()
            .iter()
            .map(|(_, label, value)| format!("{label} = {value}"))
            .collect(),
        unused_terms: layout.unused.iter().map(|t| t.to_string()).collect(),
    };
    for x in observations {
        let x_ckpt: Vec<f64> = layout
            .obs_from
            .iter()
            .map(|source| match source {
                ObsSource::Controller {
                    index,
                    scale,
                    offset,
                } => f64::from(*scale) * f64::from(x[*index]) + f64::from(*offset),
                ObsSource::Held { value, .. } => f64::from(*value),
            })
            .collect();
        let y_ckpt = checkpoint_forward(actor, layout.normaliser_eps, &x_ckpt);
        let y_f32 = checkpoint_forward_f32(actor, layout.normaliser_eps, &x_ckpt);
        let mut y = [0.0f32; MAX_ACTION_DIM];
        let _ = policy.infer(x, &mut y);
        for (j, t) in layout.action_to.iter().enumerate() {
            let want = f64::from(t.scale) * y_ckpt[j] + f64::from(t.offset);
            let gap = (f64::from(y[t.index]) - want).abs();
            report.max_abs_error = report.max_abs_error.max(gap);
            report.max_output = report.max_output.max(want.abs());
            report.max_relative_error = report.max_relative_error.max(gap / want.abs().max(1.0));
            let f32_gap = (f64::from(t.scale) * (f64::from(y_f32[j]) - y_ckpt[j])).abs();
            report.f32_pass_relative_error = report
                .f32_pass_relative_error
                .max(f32_gap / want.abs().max(1.0));
        }
    }
    report
}
