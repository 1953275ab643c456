//! `train quantize`: an f32 policy file as an int8 one (`docs/design.md`, "The int8 policy"),
//! calibrated on the observations the f32 policy meets in closed loop, and
//! how far the int8 policy's actions are from the f32 policy's on the observations the f32 policy
//! meets in closed loop.

use controller::layout::MAX_ACTION_DIM;
use controller::policy::int8::{
    Int8LayerRef, Int8PolicyFile, encode_int8_policy, int8_encoded_len,
};
use controller::policy::{Policy, PolicyError, PolicyFile};
use sim_core::policy_io::policy_tensors;

/// How `train quantize` chooses the int8 weights.
#[derive(Clone, Copy, Debug)]
pub struct QuantiseOptions {
    /// Compensate each weight's rounding error in the row's weights not yet rounded (GPTQ) rather
    /// than rounding each to the nearest step (true).
    pub gptq: bool,
    /// GPTQ's damping: added to the Hessian's diagonal as a fraction of its mean (0.01, the
    /// paper's).
    pub damping: f64,
}

impl Default for QuantiseOptions {
    fn default() -> Self {
        Self {
            gptq: true,
            damping: 0.01,
        }
    }
}

/// The int8 file of the f32 policy file `bytes` (with its parameters `params`), calibrated on
/// `calibration` (observations in the controller's order, as the policy receives them):
///
/// 1. a normaliser `(x - mean) / std` from the calibration's per-input mean and standard deviation
///    (1 for an input that does not vary), its inverse folded into the first layer (composed with
///    the file's own normaliser when it has one), so that every input of the first layer spans
///    about the same range and shares the per-vector activation scale fairly;
/// 2. per layer, one symmetric scale per output row, `max |w| / 127`, and the weights rounded to
///    it, with GPTQ's compensation (Frantar et al., 2022: each input column's rounding error spread
///    over the columns not yet rounded through the inverse Hessian `2 X^T X / N` of the layer's
///    inputs `X` on the calibration, the inputs taken through the layers already quantised).
pub fn quantise_file(
    bytes: &[u8],
    params: &[f32],
    calibration: &[Vec<f32>],
    options: QuantiseOptions,
) -> Result<Vec<u8>, PolicyError> {
    let file = PolicyFile::parse(bytes)?;
    let tensors = policy_tensors(&file, params).ok_or(PolicyError::ParamsMismatch)?;
    let n_obs = tensors.layers[0].n_in;
    let (mean, std) = calibration_normaliser(calibration, n_obs);
    let mut layers: Vec<(usize, usize, Vec<f64>, Vec<f64>)> = tensors
        .layers
        .iter()
        .map(|l| {
            (
                l.n_in,
                l.n_out,
                l.weight.iter().map(|&w| f64::from(w)).collect(),
                l.bias.iter().map(|&b| f64::from(b)).collect(),
            )
        })
        .collect();
    fold_normaliser(&mut layers[0], tensors.normaliser.as_ref(), &mean, &std);
    let mut inputs: Vec<Vec<f64>> = calibration
        .iter()
        .map(|x| {
            x.iter()
                .zip(&mean)
                .zip(&std)
                .map(|((&v, &m), &s)| f64::from((v - m) / s))
                .collect()
        })
        .collect();
    let mut quantised = Vec::with_capacity(4);
    for (l, (n_in, n_out, weight, bias)) in layers.iter().enumerate() {
        let (scales, q) = if options.gptq {
            gptq(weight, *n_in, *n_out, &inputs, options.damping)
        } else {
            round_to_nearest(weight, *n_in, *n_out)
        };
        if l < 3 {
            inputs = inputs
                .iter()
                .map(|x| dequantised_forward(&q, &scales, bias, *n_in, x, true))
                .collect();
        }
        quantised.push((
            scales.iter().map(|&s| s as f32).collect::<Vec<f32>>(),
            bias.iter().map(|&b| b as f32).collect::<Vec<f32>>(),
            q,
        ));
    }
    let refs: [Int8LayerRef<'_>; 4] = core::array::from_fn(|l| Int8LayerRef {
        scales: &quantised[l].0,
        biases: &quantised[l].1,
        weights: &quantised[l].2,
    });
    let mut header = *file.header();
    header.normaliser = true;
    let mut out = vec![0u8; int8_encoded_len(&header)?];
    let n = encode_int8_policy(&header, Some((&mean, &std)), &refs, &mut out)?;
    out.truncate(n);
    Int8PolicyFile::parse(&out)?;
    Ok(out)
}

/// The calibration's per-input mean and standard deviation (1 where it is below 1e-6).
fn calibration_normaliser(calibration: &[Vec<f32>], n: usize) -> (Vec<f32>, Vec<f32>) {
    let count = calibration.len().max(1) as f64;
    let mean: Vec<f64> = (0..n)
        .map(|i| calibration.iter().map(|x| f64::from(x[i])).sum::<f64>() / count)
        .collect();
    let std = (0..n)
        .map(|i| {
            let var = calibration
                .iter()
                .map(|x| (f64::from(x[i]) - mean[i]).powi(2))
                .sum::<f64>()
                / count;
            if var.sqrt() > 1e-6 {
                var.sqrt() as f32
            } else {
                1.0
            }
        })
        .collect();
    (mean.iter().map(|&m| m as f32).collect(), std)
}

/// Re-expresses the first layer for inputs `(x - mean) / std` instead of the file's normaliser
/// `(x - m1) / s1` (or `x`): `W' = W s / s1` per input, `b' = b + W (mean - m1) / s1`.
fn fold_normaliser(
    layer: &mut (usize, usize, Vec<f64>, Vec<f64>),
    own: Option<&(Vec<f32>, Vec<f32>)>,
    mean: &[f32],
    std: &[f32],
) {
    let (n_in, _, weight, bias) = layer;
    for (row, b) in weight.chunks_exact_mut(*n_in).zip(bias.iter_mut()) {
        for (i, w) in row.iter_mut().enumerate() {
            let (m1, s1) = own.map_or((0.0, 1.0), |(m, s)| (f64::from(m[i]), f64::from(s[i])));
            *b += *w * (f64::from(mean[i]) - m1) / s1;
            *w *= f64::from(std[i]) / s1;
        }
    }
}

/// Each row's scale `max |w| / 127` and its weights rounded to the nearest step.
fn round_to_nearest(weight: &[f64], n_in: usize, n_out: usize) -> (Vec<f64>, Vec<i8>) {
    let scales = row_scales(weight, n_in);
    let q = (0..n_out * n_in)
        .map(|k| step(weight[k], scales[k / n_in]))
        .collect();
    (scales, q)
}

fn row_scales(weight: &[f64], n_in: usize) -> Vec<f64> {
    weight
        .chunks_exact(n_in)
        .map(|row| row.iter().fold(0.0f64, |m, w| m.max(w.abs())) / 127.0)
        .collect()
}

/// `w` in steps of `scale`, the nearest within -127..=127.
fn step(w: f64, scale: f64) -> i8 {
    if scale == 0.0 {
        0
    } else {
        (w / scale).round_ties_even().clamp(-127.0, 127.0) as i8
    }
}

/// GPTQ on one layer (row-major `n_out x n_in` weights, calibration inputs `x`): the rows' scales
/// and their int8 weights.
fn gptq(
    weight: &[f64],
    n_in: usize,
    n_out: usize,
    x: &[Vec<f64>],
    damping: f64,
) -> (Vec<f64>, Vec<i8>) {
    use nalgebra::DMatrix;
    let scales = row_scales(weight, n_in);
    let samples = DMatrix::from_fn(x.len(), n_in, |r, c| x[r][c]);
    let mut h = samples.tr_mul(&samples) * (2.0 / x.len().max(1) as f64);
    let mut w = weight.to_vec();
    let mean_diagonal = h.diagonal().mean();
    for i in 0..n_in {
        if h[(i, i)] == 0.0 {
            // An input that is always zero: its weights do not matter; round them as they are.
            h[(i, i)] = 1.0;
        }
        h[(i, i)] += damping * mean_diagonal.max(f64::MIN_POSITIVE);
    }
    let Some(inverse) = h.cholesky().map(|c| c.inverse()) else {
        return round_to_nearest(weight, n_in, n_out);
    };
    let Some(upper) = inverse.cholesky().map(|c| c.l().transpose()) else {
        return round_to_nearest(weight, n_in, n_out);
    };
    let mut q = vec![0i8; n_out * n_in];
    for i in 0..n_in {
        let u_ii = upper[(i, i)];
        let u_row: Vec<f64> = (i + 1..n_in).map(|j| upper[(i, j)]).collect();
        for o in 0..n_out {
            let row = &mut w[o * n_in..(o + 1) * n_in];
            let qv = step(row[i], scales[o]);
            q[o * n_in + i] = qv;
            let error = (row[i] - f64::from(qv) * scales[o]) / u_ii;
            for (wj, &u) in row[i + 1..].iter_mut().zip(&u_row) {
                *wj -= error * u;
            }
        }
    }
    (scales, q)
}

/// One layer of the dequantised network on `x` (ELU when `elu`), in f64.
fn dequantised_forward(
    q: &[i8],
    scales: &[f64],
    bias: &[f64],
    n_in: usize,
    x: &[f64],
    elu: bool,
) -> Vec<f64> {
    q.chunks_exact(n_in)
        .zip(scales)
        .zip(bias)
        .map(|((row, s), b)| {
            let y = s * row
                .iter()
                .zip(x)
                .map(|(&w, v)| f64::from(w) * v)
                .sum::<f64>()
                + b;
            if elu && y < 0.0 { y.exp_m1() } else { y }
        })
        .collect()
}

/// The int8 policy's actions against the f32 policy's, per action, relative to the range the f32
/// policy's action spans over the observations.
#[derive(Clone, Debug, serde::Serialize)]
pub struct AccuracyReport {
    /// Observations compared.
    pub observations: usize,
    /// Per action: the f32 policy's range (largest minus smallest) over the observations.
    pub f32_range: Vec<f32>,
    /// Per action: the largest `|int8 - f32|`.
    pub max_abs_error: Vec<f32>,
    /// Per action: the root mean square of `int8 - f32`.
    pub rms_error: Vec<f32>,
    /// The largest of `max_abs_error / f32_range` over the actions.
    pub max_relative_error: f32,
    /// The largest of `rms_error / f32_range` over the actions.
    pub rms_relative_error: f32,
    /// Per observation, the largest error over its actions relative to their ranges: the median
    /// over the observations.
    pub median_observation_error: f32,
    /// The same, 99th percentile.
    pub p99_observation_error: f32,
}

/// Compares `int8` with `reference` (the f32 policy) on `observations`.
pub fn accuracy(
    reference: &Policy<'_>,
    int8: &Policy<'_>,
    observations: &[Vec<f32>],
) -> AccuracyReport {
    let ad = reference.kind().action_dim();
    let mut lo = vec![f32::INFINITY; ad];
    let mut hi = vec![f32::NEG_INFINITY; ad];
    let mut max_abs = vec![0.0f32; ad];
    let mut sum_sq = vec![0.0f64; ad];
    let mut pairs = Vec::with_capacity(observations.len());
    for obs in observations {
        let (mut f, mut q) = ([0.0f32; MAX_ACTION_DIM], [0.0f32; MAX_ACTION_DIM]);
        reference.infer(obs, &mut f);
        int8.infer(obs, &mut q);
        for a in 0..ad {
            lo[a] = lo[a].min(f[a]);
            hi[a] = hi[a].max(f[a]);
            let e = q[a] - f[a];
            max_abs[a] = max_abs[a].max(e.abs());
            sum_sq[a] += f64::from(e) * f64::from(e);
        }
        pairs.push((f, q));
    }
    let n = observations.len().max(1) as f64;
    let range: Vec<f32> = lo.iter().zip(&hi).map(|(l, h)| h - l).collect();
    let rms: Vec<f32> = sum_sq.iter().map(|s| (s / n).sqrt() as f32).collect();
    let worst = |e: &[f32]| {
        e.iter()
            .zip(&range)
            .map(|(e, r)| if *r > 0.0 { e / r } else { 0.0 })
            .fold(0.0f32, f32::max)
    };
    let mut per_observation: Vec<f32> = pairs
        .iter()
        .map(|(f, q)| {
            (0..ad)
                .map(|a| {
                    if range[a] > 0.0 {
                        (q[a] - f[a]).abs() / range[a]
                    } else {
                        0.0
                    }
                })
                .fold(0.0f32, f32::max)
        })
        .collect();
    per_observation.sort_by(f32::total_cmp);
    let quantile = |p: f64| {
        per_observation
            .get(
                ((per_observation.len() as f64 * p) as usize)
                    .min(per_observation.len().saturating_sub(1)),
            )
            .copied()
            .unwrap_or(0.0)
    };
    AccuracyReport {
        median_observation_error: quantile(0.5),
        p99_observation_error: quantile(0.99),
        observations: observations.len(),
        max_relative_error: worst(&max_abs),
        rms_relative_error: worst(&rms),
        f32_range: range,
        max_abs_error: max_abs,
        rms_error: rms,
    }
}
