//! Diagnosis (not a test): where the int8 student's error comes from: the weights' rounding or
//! the activations', layer by layer, on closed-loop observations.
use controller::policy::elu;
use sim_core::policy_io::PolicyData;
use sim_core::robot::{RobotModel, default_urdf_path};

fn quant_act(x: &[f32]) -> Vec<f32> {
    let max = x.iter().fold(0.0f32, |m, v| m.max(v.abs()));
    if max == 0.0 {
        return x.to_vec();
    }
    let s = max / 32767.0;
    x.iter().map(|v| (v / s).round() * s).collect()
}

fn quant_rows(w: &[f32], n_in: usize) -> Vec<f32> {
    w.chunks(n_in)
        .flat_map(|row| {
            let max = row.iter().fold(0.0f32, |m, v| m.max(v.abs()));
            let s = max / 127.0;
            row.iter()
                .map(move |v| if s == 0.0 { 0.0 } else { (v / s).round() * s })
                .collect::<Vec<_>>()
        })
        .collect()
}

/// GPTQ (Frantar et al., 2022): rows quantised one input column at a time, each column's rounding
/// error spread over the columns not yet quantised through the inverse Hessian of the layer's
/// squared output error on the calibration inputs `x` (N x n_in).
fn gptq_rows(w: &[f32], n_in: usize, x: &[Vec<f32>]) -> Vec<f32> {
    use nalgebra::DMatrix;
    let n_out = w.len() / n_in;
    let mut h = DMatrix::<f64>::zeros(n_in, n_in);
    for v in x {
        let v = nalgebra::DVector::from_iterator(n_in, v.iter().map(|&a| f64::from(a)));
        h.ger(2.0 / x.len() as f64, &v, &v, 1.0);
    }
    let mean_diag = h.diagonal().mean();
    let mut wm = DMatrix::<f64>::from_row_slice(
        n_out,
        n_in,
        &w.iter().map(|&a| f64::from(a)).collect::<Vec<_>>(),
    );
    for i in 0..n_in {
        if h[(i, i)] == 0.0 {
            h[(i, i)] = 1.0;
            wm.column_mut(i).fill(0.0);
        }
        h[(i, i)] += std::env::var("DAMP")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(0.01)
            * mean_diag;
    }
    let hinv = h.cholesky().unwrap().inverse();
    let u = hinv.cholesky().unwrap().l().transpose();
    let scales: Vec<f64> = (0..n_out).map(|o| wm.row(o).amax() / 127.0).collect();
    let mut q = DMatrix::<f64>::zeros(n_out, n_in);
    for i in 0..n_in {
        for o in 0..n_out {
            let s = scales[o];
            let wv = wm[(o, i)];
            let qv = if s == 0.0 {
                0.0
            } else {
                (wv / s).round().clamp(-127.0, 127.0) * s
            };
            q[(o, i)] = qv;
            let err = (wv - qv) / u[(i, i)];
            for j in i + 1..n_in {
                wm[(o, j)] -= err * u[(i, j)];
            }
        }
    }
    let mut out = Vec::with_capacity(w.len());
    for o in 0..n_out {
        for i in 0..n_in {
            out.push(q[(o, i)] as f32);
        }
    }
    out
}

fn main() {
    let model = RobotModel::from_urdf_file(&default_urdf_path()).unwrap();
    let data = PolicyData::load(&sim_core::policy_io::fixture_policy("student.postcard")).unwrap();
    let t = data.tensors().unwrap();
    let policy = data.policy();
    let obs = train::eval::closed_loop_observations(&model, &policy, 20, 100, 36);
    assert!(t.normaliser.is_none());
    let n = t.layers[0].n_in;
    let calibrated = std::env::args().nth(1).is_some();
    let (mean, std): (Vec<f32>, Vec<f32>) = if calibrated {
        let m: Vec<f32> = (0..n)
            .map(|i| obs.iter().map(|x| x[i]).sum::<f32>() / obs.len() as f32)
            .collect();
        let s: Vec<f32> = (0..n)
            .map(|i| {
                let v = obs.iter().map(|x| (x[i] - m[i]).powi(2)).sum::<f32>() / obs.len() as f32;
                if v.sqrt() > 1e-6 { v.sqrt() } else { 1.0 }
            })
            .collect();
        (m, s)
    } else {
        (vec![0.0; n], vec![1.0; n])
    };
    let mut t = t;
    {
        let l = &mut t.layers[0];
        for o in 0..l.n_out {
            let mut shift = 0.0f64;
            for i in 0..n {
                shift += f64::from(l.weight[o * n + i]) * f64::from(mean[i]);
                l.weight[o * n + i] *= std[i];
            }
            l.bias[o] += shift as f32;
        }
    }
    let t = t;
    let gptq = std::env::args().nth(2).is_some();
    // Each layer's inputs on the calibration observations, through the f32 network.
    let mut inputs: Vec<Vec<Vec<f32>>> = vec![
        obs.iter()
            .map(|x| {
                x.iter()
                    .zip(&mean)
                    .zip(&std)
                    .map(|((v, m), s)| (v - m) / s)
                    .collect()
            })
            .collect(),
    ];
    for (l, layer) in t.layers.iter().enumerate().take(3) {
        let next = inputs[l]
            .iter()
            .map(|h| {
                (0..layer.n_out)
                    .map(|o| {
                        let row = &layer.weight[o * layer.n_in..(o + 1) * layer.n_in];
                        elu(row.iter().zip(h).map(|(a, b)| a * b).sum::<f32>() + layer.bias[o])
                    })
                    .collect()
            })
            .collect();
        inputs.push(next);
    }
    let qw: Vec<Vec<f32>> = t
        .layers
        .iter()
        .enumerate()
        .map(|(l, layer)| {
            if gptq {
                gptq_rows(&layer.weight, layer.n_in, &inputs[l])
            } else {
                quant_rows(&layer.weight, layer.n_in)
            }
        })
        .collect();
    let forward = |x: &[f32], wq: bool, aq: bool, only: Option<usize>| -> Vec<f32> {
        let mut h: Vec<f32> = x
            .iter()
            .zip(&mean)
            .zip(&std)
            .map(|((v, m), s)| (v - m) / s)
            .collect();
        for (l, layer) in t.layers.iter().enumerate() {
            let on = only.is_none_or(|k| k == l);
            let input = if aq && on { quant_act(&h) } else { h.clone() };
            let w = if wq && on { &qw[l] } else { &layer.weight };
            let mut y: Vec<f32> = (0..layer.n_out)
                .map(|o| {
                    let row = &w[o * layer.n_in..(o + 1) * layer.n_in];
                    row.iter()
                        .zip(&input)
                        .map(|(a, b)| f64::from(*a) * f64::from(*b))
                        .sum::<f64>() as f32
                        + layer.bias[o]
                })
                .collect();
            if l < 3 {
                y = y.into_iter().map(elu).collect();
            }
            h = y;
        }
        h
    };
    let mut maxes: Vec<f32> = obs
        .iter()
        .map(|x| {
            x.iter()
                .zip(&mean)
                .zip(&std)
                .map(|((v, m), s)| ((v - m) / s).abs())
                .fold(0.0, f32::max)
        })
        .collect();
    maxes.sort_by(f32::total_cmp);
    println!(
        "normalised obs max |x|: median {:.1}, 90 % {:.1}, 99 % {:.1}, max {:.1}",
        maxes[maxes.len() / 2],
        maxes[maxes.len() * 9 / 10],
        maxes[maxes.len() * 99 / 100],
        maxes[maxes.len() - 1]
    );
    let reference: Vec<Vec<f32>> = obs.iter().map(|x| forward(x, false, false, None)).collect();
    let ad = reference[0].len();
    let range: Vec<f32> = (0..ad)
        .map(|a| {
            let (lo, hi) = reference
                .iter()
                .fold((f32::MAX, f32::MIN), |(l, h), r| (l.min(r[a]), h.max(r[a])));
            hi - lo
        })
        .collect();
    let report = |name: &str, wq: bool, aq: bool, only: Option<usize>| {
        let mut worst = 0.0f32;
        let mut sq = vec![0.0f64; ad];
        let mut per_obs = Vec::new();
        for (x, r) in obs.iter().zip(&reference) {
            let y = forward(x, wq, aq, only);
            let mut w = 0.0f32;
            for a in 0..ad {
                let e = (y[a] - r[a]) / range[a];
                worst = worst.max(e.abs());
                w = w.max(e.abs());
                sq[a] += f64::from(e * e);
            }
            per_obs.push(w);
        }
        per_obs.sort_by(f32::total_cmp);
        let k = per_obs.len();
        println!(
            "   per observation: median {:.3} %, 99 % {:.3} %, 99.9 % {:.3} %, > 1 %: {}",
            100.0 * per_obs[k / 2],
            100.0 * per_obs[k * 99 / 100],
            100.0 * per_obs[k * 999 / 1000],
            per_obs.iter().filter(|&&e| e > 0.01).count()
        );
        let rms = sq
            .iter()
            .map(|s| (s / obs.len() as f64).sqrt())
            .fold(0.0, f64::max);
        println!(
            "{name:40} max {:.3} %  rms {:.3} %",
            100.0 * worst,
            100.0 * rms
        );
    };
    report("weights and activations", true, true, None);
    report("weights only", true, false, None);
    report("activations only", false, true, None);
    for l in 0..4 {
        report(&format!("weights of layer {l} only"), true, false, Some(l));
        report(
            &format!("activations of layer {l} only"),
            false,
            true,
            Some(l),
        );
    }
}
