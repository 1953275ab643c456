//! A multilayer perceptron whose sizes are in its type: three ELU hidden layers and a linear output.
//!
//! # Arithmetic order
//! Float addition is not associative, and the compiler never reorders it, so the order written here is
//! the order every target computes: each dot product keeps [`LANES`] partial sums (lane `k` sums the
//! products of elements `k, k + LANES, k + 2 LANES, ...` of the whole chunks), folds them in a fixed
//! pairwise tree, adds the leftover elements in index order, then the bias. The host vectorises the
//! lanes; a Cortex-M4F runs them one by one; both produce the same bits.

/// Number of independent partial sums per dot product (see the module docs).
pub const LANES: usize = 16;

/// The exponential linear unit, `x` for `x > 0` and `exp(x) - 1` otherwise (alpha = 1, as the
/// reference networks use, REFERENCE 10). Uses `libm::expf` on every target (about 1 ulp, pure Rust),
/// never std's `exp`, so that the host, the firmware and the trainer run one function.
#[inline]
pub fn elu(x: f32) -> f32 {
    if x > 0.0 { x } else { libm::expf(x) - 1.0 }
}

#[inline(always)]
fn dot<const N: usize>(w: &[f32; N], x: &[f32; N]) -> f32 {
    let mut acc = [0.0f32; LANES];
    let (w_chunks, w_tail) = w.as_chunks::<LANES>();
    let (x_chunks, x_tail) = x.as_chunks::<LANES>();
    for (wc, xc) in w_chunks.iter().zip(x_chunks) {
        for k in 0..LANES {
            acc[k] += wc[k] * xc[k];
        }
    }
    // Pairwise fold: 16 -> 8 -> 4 -> 2 -> 1, lane k with lane k + half.
    let mut half = LANES / 2;
    while half > 0 {
        for k in 0..half {
            acc[k] += acc[k + half];
        }
        half /= 2;
    }
    let mut sum = acc[0];
    for (a, b) in w_tail.iter().zip(x_tail) {
        sum += a * b;
    }
    sum
}

/// A fully connected layer `y = W x + b`, borrowing its parameters. `W` is row-major (`OUT` rows of
/// `IN`), the layout of PyTorch's `nn.Linear.weight`.
#[derive(Clone, Copy, Debug)]
pub struct Layer<'w, const IN: usize, const OUT: usize> {
    weight: &'w [[f32; IN]; OUT],
    bias: &'w [f32; OUT],
}

impl<'w, const IN: usize, const OUT: usize> Layer<'w, IN, OUT> {
    /// Number of parameters, `OUT * IN + OUT`.
    pub const PARAMS: usize = OUT * IN + OUT;

    /// Splits this layer's parameters (weights row by row, then biases) off the front of `params`;
    /// returns the layer and the rest, or `None` if `params` is too short.
    pub fn split_from(params: &'w [f32]) -> Option<(Self, &'w [f32])> {
        let (weight, rest) = params.split_at_checked(OUT * IN)?;
        let (bias, rest) = rest.split_at_checked(OUT)?;
        let (rows, []) = weight.as_chunks::<IN>() else {
            return None;
        };
        Some((
            Self {
                weight: rows.try_into().ok()?,
                bias: bias.try_into().ok()?,
            },
            rest,
        ))
    }

    /// `y = W x + b`.
    #[inline]
    pub fn forward(&self, x: &[f32; IN], y: &mut [f32; OUT]) {
        for ((y, row), b) in y.iter_mut().zip(self.weight).zip(self.bias) {
            *y = dot(row, x) + b;
        }
    }

    /// `y = elu(W x + b)`.
    #[inline]
    pub fn forward_elu(&self, x: &[f32; IN], y: &mut [f32; OUT]) {
        self.forward(x, y);
        for v in y.iter_mut() {
            *v = elu(*v);
        }
    }
}

/// `IN -> H1 -> H2 -> H3 -> OUT`, ELU after each hidden layer, linear output: the paper's four fully
/// connected layers (section 4.1). Parameters are borrowed, so they may stay in flash.
#[derive(Clone, Copy, Debug)]
pub struct Mlp<
    'w,
    const IN: usize,
    const H1: usize,
    const H2: usize,
    const H3: usize,
    const OUT: usize,
> {
    l1: Layer<'w, IN, H1>,
    l2: Layer<'w, H1, H2>,
    l3: Layer<'w, H2, H3>,
    l4: Layer<'w, H3, OUT>,
}

impl<'w, const IN: usize, const H1: usize, const H2: usize, const H3: usize, const OUT: usize>
    Mlp<'w, IN, H1, H2, H3, OUT>
{
    /// Number of parameters of the four layers.
    pub const PARAMS: usize = Layer::<IN, H1>::PARAMS
        + Layer::<H1, H2>::PARAMS
        + Layer::<H2, H3>::PARAMS
        + Layer::<H3, OUT>::PARAMS;

    /// Builds the network from its flat parameters: for each layer in order, its weights row by row,
    /// then its biases. `None` unless `params.len() == Self::PARAMS`.
    pub fn from_params(params: &'w [f32]) -> Option<Self> {
        let (l1, rest) = Layer::split_from(params)?;
        let (l2, rest) = Layer::split_from(rest)?;
        let (l3, rest) = Layer::split_from(rest)?;
        let (l4, rest) = Layer::split_from(rest)?;
        rest.is_empty().then_some(Self { l1, l2, l3, l4 })
    }

    /// The forward pass. Hidden activations live on the stack (`4 (H1 + H2 + H3)` bytes); nothing is
    /// allocated and nothing can panic.
    pub fn forward(&self, x: &[f32; IN], out: &mut [f32; OUT]) {
        let mut h1 = [0.0; H1];
        let mut h2 = [0.0; H2];
        let mut h3 = [0.0; H3];
        self.l1.forward_elu(x, &mut h1);
        self.l2.forward_elu(&h1, &mut h2);
        self.l3.forward_elu(&h2, &mut h3);
        self.l4.forward(&h3, out);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn elu_matches_definition() {
        for i in -400..=400 {
            let x = i as f32 * 0.025;
            let want = if x > 0.0 {
                x as f64
            } else {
                (x as f64).exp() - 1.0
            };
            let got = elu(x) as f64;
            assert!((got - want).abs() <= 2e-7, "x {x}: {got} vs {want}");
        }
        assert_eq!(elu(-1000.0), -1.0);
        assert_eq!(elu(0.0), 0.0);
    }

    #[test]
    fn dot_fixed_order_on_small_vector() {
        // 17 elements: one chunk of 16 folded pairwise, then the tail element.
        let w: [f32; 17] = core::array::from_fn(|i| i as f32);
        let x = [1.0f32; 17];
        assert_eq!(dot(&w, &x), (0..17).sum::<i32>() as f32);
    }

    #[test]
    fn from_params_rejects_wrong_length() {
        let p = [0.0f32; Mlp::<3, 4, 4, 4, 2>::PARAMS + 1];
        assert!(Mlp::<3, 4, 4, 4, 2>::from_params(&p).is_none());
        assert!(Mlp::<3, 4, 4, 4, 2>::from_params(&p[..Mlp::<3, 4, 4, 4, 2>::PARAMS]).is_some());
        assert!(Mlp::<3, 4, 4, 4, 2>::from_params(&p[..10]).is_none());
    }
}
