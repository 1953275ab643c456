//! A multilayer perceptron whose sizes are in its type: three ELU hidden layers and a linear output.
//!
//! # Weight layout
//! Each layer's weights are stored in *panels* of [`PANEL_WIDTH`] outputs: for each full panel, for
//! each input `i`, the weights from input `i` to the panel's 32 outputs; then, for the last
//! `OUT % 32` outputs, for each input, their weights; then the `OUT` biases. This is PyTorch's
//! `nn.Linear.weight` (row-major `OUT x IN`) permuted so that the inner loop reads memory
//! sequentially; [`pack_linear`] and [`unpack_linear`] convert.
//!
//! # Arithmetic order
//! Output `o` is `y_o = (((0 + x_0 w_o0) + x_1 w_o1) + ... + x_{IN-1} w_o,IN-1) + b_o`: every product
//! rounded, every sum taken in input order. Float addition is not associative and Rust never reorders
//! or fuses it, so this is what every target computes, whatever its loop structure: the host keeps a
//! panel's 32 outputs in SIMD registers, a Cortex-M4F a few in FPU registers; the bits are the same.

use super::activation::elu;

/// Outputs per weight panel (see the module docs). Part of the policy file format.
pub const PANEL_WIDTH: usize = 32;

/// Converts a row-major `n_out x n_in` weight matrix (PyTorch's `nn.Linear.weight`) into the panel
/// layout of the module docs. Returns `false`, leaving `packed` unchanged, unless both slices hold
/// `n_in * n_out` values.
pub fn pack_linear(row_major: &[f32], n_in: usize, n_out: usize, packed: &mut [f32]) -> bool {
    permute(row_major, n_in, n_out, packed, true)
}

/// The inverse of [`pack_linear`].
pub fn unpack_linear(packed: &[f32], n_in: usize, n_out: usize, row_major: &mut [f32]) -> bool {
    permute(packed, n_in, n_out, row_major, false)
}

fn permute(src: &[f32], n_in: usize, n_out: usize, dst: &mut [f32], pack: bool) -> bool {
    let Some(n) = n_in.checked_mul(n_out) else {
        return false;
    };
    if src.len() != n || dst.len() != n {
        return false;
    }
    let full = n_out / PANEL_WIDTH;
    let tail = n_out - full * PANEL_WIDTH;
    for o in 0..n_out {
        let (panel, col, width) = if o < full * PANEL_WIDTH {
            (o / PANEL_WIDTH, o % PANEL_WIDTH, PANEL_WIDTH)
        } else {
            (full, o - full * PANEL_WIDTH, tail)
        };
        for i in 0..n_in {
            let packed_at = panel * PANEL_WIDTH * n_in + i * width + col;
            let row_at = o * n_in + i;
            let (from, to) = if pack {
                (row_at, packed_at)
            } else {
                (packed_at, row_at)
            };
            // In range by construction (both are below n_in * n_out = len); `get` keeps a
            // mistake here from panicking.
            if let (Some(d), Some(&v)) = (dst.get_mut(to), src.get(from)) {
                *d = v;
            }
        }
    }
    true
}

/// A fully connected layer `y = W x + b`, borrowing its parameters in the panel layout of the module
/// docs.
#[derive(Clone, Copy, Debug)]
pub struct Layer<'w, const IN: usize, const OUT: usize> {
    /// Full panels: `OUT / 32` of them, each `IN` rows of 32 weights.
    panels: &'w [[[f32; PANEL_WIDTH]; IN]],
    /// The last `OUT % 32` outputs: `IN` rows of `OUT % 32` weights, flattened.
    tail: &'w [f32],
    bias: &'w [f32; OUT],
}

impl<'w, const IN: usize, const OUT: usize> Layer<'w, IN, OUT> {
    /// Number of parameters, `OUT * IN + OUT`.
    pub const PARAMS: usize = OUT * IN + OUT;
    const FULL_PANELS: usize = OUT / PANEL_WIDTH;
    const TAIL: usize = OUT % PANEL_WIDTH;

    /// Splits this layer's parameters (panelled weights, then the biases) off the front of `params`;
    /// returns the layer and the rest, or `None` if `params` is too short.
    pub fn split_from(params: &'w [f32]) -> Option<(Self, &'w [f32])> {
        let (panels, rest) = params.split_at_checked(Self::FULL_PANELS * IN * PANEL_WIDTH)?;
        let (tail, rest) = rest.split_at_checked(Self::TAIL * IN)?;
        let (bias, rest) = rest.split_at_checked(OUT)?;
        let (rows, []) = panels.as_chunks::<PANEL_WIDTH>() else {
            return None;
        };
        let (panels, []) = rows.as_chunks::<IN>() else {
            return None;
        };
        let layer = Self {
            panels,
            tail,
            bias: bias.try_into().ok()?,
        };
        Some((layer, rest))
    }

    /// `y = W x + b`, in the order of the module docs.
    ///
    /// Never inlined: a panel's 32 accumulators fill the Cortex-M4F's 32 float registers, and inlined
    /// into `Controller::step` they spill as soon as `step` holds a few more values
    /// (the instruction counts are in `hil/README.md`).
    #[inline(never)]
    pub fn forward(&self, x: &[f32; IN], y: &mut [f32; OUT]) {
        let (y_panels, y_tail) = y.as_chunks_mut::<PANEL_WIDTH>();
        for (panel, y_panel) in self.panels.iter().zip(y_panels) {
            let mut acc = [0.0f32; PANEL_WIDTH];
            for (w, &xi) in panel.iter().zip(x) {
                for (a, w) in acc.iter_mut().zip(w) {
                    *a += xi * w;
                }
            }
            *y_panel = acc;
        }
        y_tail.fill(0.0);
        if Self::TAIL > 0 {
            for (w, &xi) in self.tail.chunks_exact(Self::TAIL).zip(x) {
                for (a, w) in y_tail.iter_mut().zip(w) {
                    *a += xi * w;
                }
            }
        }
        for (y, b) in y.iter_mut().zip(self.bias) {
            *y += b;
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

    /// Builds the network from its flat parameters: for each layer in order, its weights in the panel
    /// layout, then its biases. `None` unless `params.len() == Self::PARAMS`.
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
    fn layer_sums_in_input_order() {
        // 2 inputs, 33 outputs: one panel and a tail of one. Row-major weights w[o] = [1e8, o].
        let row_major: [f32; 66] =
            core::array::from_fn(|k| if k % 2 == 0 { 1.0e8 } else { (k / 2) as f32 });
        let mut params = [-1.0e8f32; 66 + 33]; // biases -1e8
        assert!(pack_linear(&row_major, 2, 33, &mut params[..66]));
        let (layer, rest) = Layer::<2, 33>::split_from(&params).unwrap();
        assert!(rest.is_empty());
        let mut y = [0.0; 33];
        layer.forward(&[1.0, 1.0], &mut y);
        // (1e8 + o) rounds to a multiple of 8 in f32 before the bias is added: order made visible.
        for (o, v) in y.iter().enumerate() {
            assert_eq!(*v, (1.0e8f32 + o as f32) - 1.0e8, "output {o}");
        }
    }

    #[test]
    fn pack_round_trips_and_lays_out_panels() {
        let (n_in, n_out) = (3, 70); // two full panels and a tail of 6
        let rm: [f32; 210] = core::array::from_fn(|k| k as f32);
        let mut packed = [0.0; 210];
        let mut back = [0.0; 210];
        assert!(pack_linear(&rm, n_in, n_out, &mut packed));
        assert!(unpack_linear(&packed, n_in, n_out, &mut back));
        assert_eq!(rm, back);
        // Panel 0, input 1, output 2 is row-major (2, 1).
        assert_eq!(packed[PANEL_WIDTH + 2], rm[2 * n_in + 1]);
        // Tail (outputs 64..70), input 2, output 65.
        assert_eq!(
            packed[2 * PANEL_WIDTH * n_in + 2 * 6 + 1],
            rm[65 * n_in + 2]
        );
        assert!(!pack_linear(&rm[1..], n_in, n_out, &mut packed));
    }

    #[test]
    fn from_params_rejects_wrong_length() {
        let p = [0.0f32; Mlp::<3, 4, 4, 4, 2>::PARAMS + 1];
        assert!(Mlp::<3, 4, 4, 4, 2>::from_params(&p).is_none());
        assert!(Mlp::<3, 4, 4, 4, 2>::from_params(&p[..Mlp::<3, 4, 4, 4, 2>::PARAMS]).is_some());
        assert!(Mlp::<3, 4, 4, 4, 2>::from_params(&p[..10]).is_none());
    }
}
