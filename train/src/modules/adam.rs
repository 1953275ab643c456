//! Adam (Kingma and Ba) over a list of flat parameter slices, with PyTorch's defaults.

/// Adam state for a fixed list of tensors.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Adam {
    /// Learning rate (set by the caller; PPO adapts it).
    pub lr: f32,
    beta1: f32,
    beta2: f32,
    eps: f32,
    t: i32,
    m: Vec<Vec<f32>>,
    v: Vec<Vec<f32>>,
}

impl Adam {
    /// Adam for tensors of the given lengths, betas (0.9, 0.999), eps 1e-8.
    pub fn new(lengths: &[usize], lr: f32) -> Self {
        Self {
            lr,
            beta1: 0.9,
            beta2: 0.999,
            eps: 1e-8,
            t: 0,
            m: lengths.iter().map(|&n| vec![0.0; n]).collect(),
            v: lengths.iter().map(|&n| vec![0.0; n]).collect(),
        }
    }

    /// One step: `p -= lr * m_hat / (sqrt(v_hat) + eps)`, `m = b1 m + (1 - b1) g`,
    /// `v = b2 v + (1 - b2) g^2`, bias-corrected by `1 - b^t`.
    pub fn step(&mut self, params: &mut [&mut [f32]], grads: &[&[f32]]) {
        self.step_where(params, grads, |_| true);
    }

    /// [`Self::step`] that moves only the tensors `k` with `moves(k)`; the others' moments still
    /// follow their gradients (a frozen network's, so that its first steps once it moves are sized
    /// by its gradients' history rather than Adam's first, sign-like, steps).
    pub fn step_where(
        &mut self,
        params: &mut [&mut [f32]],
        grads: &[&[f32]],
        moves: impl Fn(usize) -> bool,
    ) {
        self.t += 1;
        let (b1, b2, lr, eps) = (self.beta1, self.beta2, self.lr, self.eps);
        let c1 = 1.0 - b1.powi(self.t);
        let c2 = 1.0 - b2.powi(self.t);
        for (k, (((p, g), m), v)) in params
            .iter_mut()
            .zip(grads)
            .zip(&mut self.m)
            .zip(&mut self.v)
            .enumerate()
        {
            let moving = moves(k);
            for (((p, g), m), v) in p
                .iter_mut()
                .zip(g.iter())
                .zip(m.iter_mut())
                .zip(v.iter_mut())
            {
                *m = b1 * *m + (1.0 - b1) * g;
                *v = b2 * *v + (1.0 - b2) * g * g;
                if moving {
                    *p -= lr * (*m / c1) / ((*v / c2).sqrt() + eps);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_held_tensor_stays_while_its_moments_follow_its_gradients() {
        let mut adam = Adam::new(&[1, 1], 0.1);
        let (mut a, mut b) = ([1.0f32], [1.0f32]);
        // Alternating gradients: noise with no direction.
        for k in 0..50 {
            let g = if k % 2 == 0 { [1.0f32] } else { [-1.0f32] };
            adam.step_where(&mut [&mut a, &mut b], &[&g, &g], |k| k == 1);
        }
        assert_eq!(a, [1.0], "the held tensor moved");
        // Released, its first step is sized by that history: far below the learning rate, where a
        // tensor without history would take a full `lr` step (Adam's first step is sign-like).
        let before = a[0];
        adam.step_where(&mut [&mut a, &mut b], &[&[1.0], &[1.0]], |_| true);
        let moved = (a[0] - before).abs();
        assert!(moved < 0.05, "moved {moved}");
        let mut fresh = Adam::new(&[1], 0.1);
        let mut c = [1.0f32];
        fresh.step(&mut [&mut c], &[&[1.0]]);
        assert!((c[0] - 0.9).abs() < 1e-6, "a first step is lr: {}", c[0]);
    }
}
