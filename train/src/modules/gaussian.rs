//! A diagonal Gaussian policy with a state-independent, learnable log standard deviation (rsl_rl's
//! `noise_std_type = "log"`; REFERENCE 7.1: initial std 1.0).

use nalgebra::DVector;
use rand::Rng;
use rand::RngExt;

use super::Batch;

/// `ln(2 pi)`.
pub const LOG_2PI: f32 = 1.837_877_1;

/// The actor: an MLP for the mean and a learnable `log std` per action.
#[derive(Clone, Debug, PartialEq)]
pub struct GaussianPolicy {
    /// Mean network.
    pub mean: super::Mlp,
    /// Log standard deviation per action.
    pub log_std: DVector<f32>,
}

/// A draw from the standard normal distribution.
pub fn standard_normal(rng: &mut impl Rng) -> f32 {
    // Box-Muller on (0, 1]: exact and deterministic.
    let u1: f32 = 1.0 - rng.random_range(0.0..1.0f32);
    let u2: f32 = rng.random_range(0.0..1.0f32);
    (-2.0 * u1.ln()).sqrt() * (2.0 * core::f32::consts::PI * u2).cos()
}

impl GaussianPolicy {
    /// Samples actions `mean + std * eps` for a batch of means (`batch x act`).
    pub fn sample(&self, mean: &Batch, rng: &mut impl Rng) -> Batch {
        let std = self.log_std.map(f32::exp);
        let mut a = mean.clone();
        for r in 0..a.rows() {
            for c in 0..a.cols() {
                a[(r, c)] += std[c] * standard_normal(rng);
            }
        }
        a
    }

    /// Log-probability of each row of `actions` under means `mean`.
    pub fn log_prob(&self, mean: &Batch, actions: &Batch) -> DVector<f32> {
        DVector::from_fn(mean.rows(), |r, _| {
            (0..mean.cols())
                .map(|c| {
                    let s = self.log_std[c];
                    let z = (actions[(r, c)] - mean[(r, c)]) * (-s).exp();
                    -0.5 * z * z - s - 0.5 * LOG_2PI
                })
                .sum()
        })
    }

    /// [`Self::log_prob`] into a reused buffer.
    pub fn log_prob_into(&self, mean: &Batch, actions: &Batch, out: &mut Vec<f32>) {
        out.clear();
        out.extend((0..mean.rows()).map(|r| {
            (0..mean.cols())
                .map(|c| {
                    let s = self.log_std[c];
                    let z = (actions[(r, c)] - mean[(r, c)]) * (-s).exp();
                    -0.5 * z * z - s - 0.5 * LOG_2PI
                })
                .sum::<f32>()
        }));
    }

    /// Entropy of the distribution (the same for every state).
    pub fn entropy(&self) -> f32 {
        self.log_std.iter().map(|s| s + 0.5 * (LOG_2PI + 1.0)).sum()
    }
}
