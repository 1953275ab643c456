//! An int8 layer and the four-layer int8 MLP (the arithmetic and the layout are in the module docs
//! of [`super`]).

use super::kernel::Int8Kernel;
use super::{ACTIVATION_MAX, CHUNK_INPUTS, GROUP_ROWS};
use crate::policy::activation::elu;

/// The most inputs a layer may have once padded (the student's 512-wide second layer): it bounds
/// the accumulators, `MAX_LAYER_INPUTS * 32767 * 127 < 2^31`, and sizes the activation buffer.
pub const MAX_LAYER_INPUTS: usize = 512;

const _: () = assert!(MAX_LAYER_INPUTS as i64 * 32767 * 127 <= i32::MAX as i64);

/// `inputs` rounded up to a multiple of 8: two weight chunks, which every kernel takes a pair at
/// a time.
pub const fn padded_inputs(inputs: usize) -> usize {
    inputs.div_ceil(2 * CHUNK_INPUTS) * 2 * CHUNK_INPUTS
}

/// A layer's quantised input, 8-aligned so that a kernel may load it a word pair at a time.
#[repr(C, align(8))]
pub(crate) struct Activations(pub(crate) [i16; MAX_LAYER_INPUTS]);

/// The 1.5 * 2^23 shift that rounds a float of magnitude below 2^22 to an integer, ties to even
/// (as in [`crate::policy::elu`]).
const ROUNDING_SHIFT: f32 = 12_582_912.0;

/// Quantises `x` into the first `x.len()` entries of `q` (the rest are left as they are) and
/// returns the scale `s_x` with `x_i ~ s_x q_i`. With `reorder`, each chunk of 4 is stored as
/// `[x0, x2, x1, x3]` (the Cortex-M4 kernel's order; see [`Int8Kernel::reorders_input`]). A NaN
/// in `x` makes the scale NaN, and an infinity makes every output of the layer NaN.
pub(crate) fn quantise_input(x: &[f32], q: &mut [i16], reorder: bool) -> f32 {
    // The largest magnitude, on the bits: for floats without their sign the integer order is the
    // float order, and every NaN's bits lie above infinity's, so a NaN wins.
    let max_bits = x.iter().fold(0u32, |m, v| m.max(v.to_bits() & 0x7fff_ffff));
    if max_bits > f32::INFINITY.to_bits() {
        return f32::NAN;
    }
    let max = f32::from_bits(max_bits);
    if max == 0.0 {
        q.iter_mut().take(x.len()).for_each(|v| *v = 0);
        return 0.0;
    }
    let inverse = ACTIVATION_MAX / max;
    // |v| <= max, so |v * inverse| rounds to at most 32767.004: no clamp is needed before the
    // rounding shift (and the saturating cast would catch what one could not foresee).
    let round = |v: f32| ((v * inverse + ROUNDING_SHIFT) - ROUNDING_SHIFT) as i16;
    if reorder {
        let (chunks, rest) = x.as_chunks::<CHUNK_INPUTS>();
        let (out, _) = q.as_chunks_mut::<CHUNK_INPUTS>();
        for (c, o) in chunks.iter().zip(out.iter_mut()) {
            *o = [round(c[0]), round(c[2]), round(c[1]), round(c[3])];
        }
        // A last, partial chunk (an input size that is not a multiple of 4), in the same order.
        if let Some(o) = out.get_mut(chunks.len()) {
            for (&v, &at) in rest.iter().zip(&[0, 2, 1, 3]) {
                if let Some(slot) = o.get_mut(at) {
                    *slot = round(v);
                }
            }
        }
    } else {
        for (slot, &v) in q.iter_mut().zip(x) {
            *slot = round(v);
        }
    }
    max / ACTIVATION_MAX
}

/// ELU over a layer's outputs. Same bits as [`elu`] on each value; on the Cortex-M4, whose FPU
/// does one value at a time, the positive ones skip the exponential.
#[inline(always)]
fn elu_in_place(y: &mut [f32]) {
    for v in y.iter_mut() {
        #[cfg(target_arch = "arm")]
        if *v > 0.0 {
            continue;
        }
        *v = elu(*v);
    }
}

/// A fully connected int8 layer `y = W x + b`, borrowing its parameters: the rows' weight scales
/// and the biases (little-endian f32, `OUT` each), then the weights in the groups of the module
/// docs.
#[derive(Clone, Copy, Debug)]
pub struct Int8Layer<'w, const IN: usize, const OUT: usize> {
    /// [`Self::BYTES`] bytes: scales, biases, weights.
    params: &'w [u8],
}

impl<'w, const IN: usize, const OUT: usize> Int8Layer<'w, IN, OUT> {
    /// Inputs once padded ([`padded_inputs`]).
    pub const PADDED_INPUTS: usize = padded_inputs(IN);
    /// Bytes of the layer's parameters: scales, biases, weights.
    pub const BYTES: usize = 8 * OUT + OUT * Self::PADDED_INPUTS;
    const SHAPE_OK: () = assert!(
        OUT.is_multiple_of(GROUP_ROWS)
            && OUT > 0
            && IN > 0
            && Self::PADDED_INPUTS <= MAX_LAYER_INPUTS,
        "an int8 layer needs a multiple of 4 outputs and at most 512 padded inputs"
    );

    /// Splits this layer's parameters off the front of `bytes`; returns the layer and the rest, or
    /// `None` if `bytes` is too short.
    pub fn split_from(bytes: &'w [u8]) -> Option<(Self, &'w [u8])> {
        let () = Self::SHAPE_OK;
        let (params, rest) = bytes.split_at_checked(Self::BYTES)?;
        Some((Self { params }, rest))
    }

    /// `y = W x + b` with `kernel` (every kernel gives the same bits).
    ///
    /// Never inlined, like the f32 layer: the kernels keep their accumulators in registers.
    #[inline(never)]
    pub fn forward_with(&self, kernel: Int8Kernel, x: &[f32; IN], y: &mut [f32; OUT]) {
        let mut q = Activations([0; MAX_LAYER_INPUTS]);
        let mut acc = [0i32; OUT];
        let (floats, weights) = self.params.split_at_checked(8 * OUT).unwrap_or_default();
        let (scales, biases) = floats.split_at_checked(4 * OUT).unwrap_or_default();
        let x_scale = match q.0.get_mut(..Self::PADDED_INPUTS) {
            Some(qx) => {
                let s = quantise_input(x, qx, kernel.reorders_input());
                kernel.dot(weights, qx, &mut acc);
                s
            }
            None => f32::NAN,
        };
        let rows = scales
            .as_chunks::<4>()
            .0
            .iter()
            .zip(biases.as_chunks::<4>().0);
        for ((y, &a), (scale, bias)) in y.iter_mut().zip(&acc).zip(rows) {
            *y = (a as f32) * (f32::from_le_bytes(*scale) * x_scale) + f32::from_le_bytes(*bias);
        }
    }

    /// `y = elu(W x + b)`.
    #[inline]
    pub fn forward_elu_with(&self, kernel: Int8Kernel, x: &[f32; IN], y: &mut [f32; OUT]) {
        self.forward_with(kernel, x, y);
        elu_in_place(y);
    }
}

/// `IN -> H1 -> H2 -> H3 -> OUT` in int8, ELU after each hidden layer: the int8 form of
/// [`crate::policy::Mlp`], borrowing its parameters (which may stay in flash).
#[derive(Clone, Copy, Debug)]
pub struct Int8Mlp<
    'w,
    const IN: usize,
    const H1: usize,
    const H2: usize,
    const H3: usize,
    const OUT: usize,
> {
    l1: Int8Layer<'w, IN, H1>,
    l2: Int8Layer<'w, H1, H2>,
    l3: Int8Layer<'w, H2, H3>,
    l4: Int8Layer<'w, H3, OUT>,
}

impl<'w, const IN: usize, const H1: usize, const H2: usize, const H3: usize, const OUT: usize>
    Int8Mlp<'w, IN, H1, H2, H3, OUT>
{
    /// Bytes of the four layers' parameters.
    pub const BYTES: usize = Int8Layer::<IN, H1>::BYTES
        + Int8Layer::<H1, H2>::BYTES
        + Int8Layer::<H2, H3>::BYTES
        + Int8Layer::<H3, OUT>::BYTES;

    /// Builds the network from its parameters, layer after layer. `None` unless `bytes.len() ==
    /// Self::BYTES`.
    pub fn from_bytes(bytes: &'w [u8]) -> Option<Self> {
        let (l1, rest) = Int8Layer::split_from(bytes)?;
        let (l2, rest) = Int8Layer::split_from(rest)?;
        let (l3, rest) = Int8Layer::split_from(rest)?;
        let (l4, rest) = Int8Layer::split_from(rest)?;
        rest.is_empty().then_some(Self { l1, l2, l3, l4 })
    }

    /// The forward pass with `kernel`. Hidden activations and each layer's quantised input live on
    /// the stack; nothing is allocated and nothing can panic.
    pub fn forward_with(&self, kernel: Int8Kernel, x: &[f32; IN], out: &mut [f32; OUT]) {
        let mut h1 = [0.0; H1];
        let mut h2 = [0.0; H2];
        let mut h3 = [0.0; H3];
        self.l1.forward_elu_with(kernel, x, &mut h1);
        self.l2.forward_elu_with(kernel, &h1, &mut h2);
        self.l3.forward_elu_with(kernel, &h2, &mut h3);
        self.l4.forward_with(kernel, &h3, out);
    }

    /// The forward pass with this machine's fastest kernel ([`Int8Kernel::best`]).
    pub fn forward(&self, x: &[f32; IN], out: &mut [f32; OUT]) {
        self.forward_with(Int8Kernel::best(), x, out);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn padding_is_to_a_multiple_of_eight() {
        assert_eq!(padded_inputs(260), 264);
        assert_eq!(padded_inputs(246), 248);
        assert_eq!(padded_inputs(247), 248);
        assert_eq!(padded_inputs(512), 512);
        assert_eq!(padded_inputs(1), 8);
    }

    #[test]
    fn quantised_input_spans_the_range_and_rounds_ties_to_even() {
        let mut q = [7i16; 8];
        // A largest magnitude of 32767 makes the inverse scale exactly 1: the ties are visible.
        let s = quantise_input(&[32767.0, 2.5, 1.5, -2.5, 0.5], &mut q, false);
        assert_eq!(s, 1.0);
        assert_eq!(&q[..5], &[32767, 2, 2, -2, 0]);
        let s = quantise_input(&[2.0, -1.0, 0.5], &mut q, false);
        assert_eq!(s, 2.0 / 32767.0);
        // -1 * 16383.5 is a tie between -16383 and -16384: the even one.
        assert_eq!(&q[..3], &[32767, -16384, 8192]);
        assert_eq!(&q[5..], &[7, 7, 7], "past the input, untouched");
        let mut r = [0i16; 4];
        quantise_input(&[1.0, 2.0, 3.0, 4.0], &mut r, true);
        let mut n = [0i16; 4];
        quantise_input(&[1.0, 2.0, 3.0, 4.0], &mut n, false);
        assert_eq!(r, [n[0], n[2], n[1], n[3]]);
        // A partial last chunk keeps the order, its padding untouched.
        let mut r = [9i16; 8];
        quantise_input(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0], &mut r, true);
        let mut n = [9i16; 8];
        quantise_input(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0], &mut n, false);
        assert_eq!(r, [n[0], n[2], n[1], n[3], n[4], 9, n[5], 9]);
    }

    #[test]
    fn quantised_input_of_zeros_and_of_nan() {
        let mut q = [5i16; 4];
        assert_eq!(quantise_input(&[0.0, -0.0], &mut q, false), 0.0);
        assert_eq!(q, [0, 0, 5, 5]);
        assert!(quantise_input(&[1.0, f32::NAN], &mut q, false).is_nan());
        assert!(quantise_input(&[f32::NAN, 1.0], &mut q, false).is_nan());
    }
}
