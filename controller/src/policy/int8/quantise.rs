//! Writing int8 policy files (used by `train quantize` and the tests); allocation-free.

use super::file::{INT8_FORMAT_VERSION, INT8_MAGIC, LayerSpan, spans};
use super::{CHUNK_INPUTS, GROUP_ROWS};
use crate::policy::file::{
    CRC, CRC_LEN, MAX_HEADER_LEN, PREFIX_LEN, PolicyError, PolicyHeader, padding,
};
use crate::policy::writer::header_len;

/// Length in bytes of the int8 file [`encode_int8_policy`] writes for `header`.
pub fn int8_encoded_len(header: &PolicyHeader) -> Result<usize, PolicyError> {
    let h = header_len(header)?;
    let (_, params) = spans(header).ok_or(PolicyError::ShapeMismatch)?;
    Ok(PREFIX_LEN + h + padding(h) + params + CRC_LEN)
}

/// One quantised layer to write: `y_o = s_o sum_i w_oi q_i + b_o` (see [`super`]).
#[derive(Clone, Copy, Debug)]
pub struct Int8LayerRef<'a> {
    /// Each output row's weight scale, at least 0, `n_out`.
    pub scales: &'a [f32],
    /// The biases, `n_out`.
    pub biases: &'a [f32],
    /// The weights, `n_out x n_in` row-major (PyTorch's order), each in -127..=127.
    pub weights: &'a [i8],
}

/// Writes an int8 policy file for `header` into `out` and returns the bytes written: the
/// normaliser `(mean, std)` if the header has one, then the four layers, their weights laid out
/// in the groups of [`super`]'s module docs with the padded inputs' weights zero. Refuses, with
/// the error the reader would give, what the reader would reject, so every file it writes parses.
pub fn encode_int8_policy(
    header: &PolicyHeader,
    normaliser: Option<(&[f32], &[f32])>,
    layers: &[Int8LayerRef<'_>; 4],
    out: &mut [u8],
) -> Result<usize, PolicyError> {
    header.check_contract()?;
    if header.normaliser != normaliser.is_some() {
        return Err(PolicyError::ShapeMismatch);
    }
    let (spans, _) = spans(header).ok_or(PolicyError::ShapeMismatch)?;
    check_layers(header, normaliser, layers, &spans)?;
    let total = int8_encoded_len(header)?;
    let out = out.get_mut(..total).ok_or(PolicyError::BufferTooSmall)?;
    out.fill(0);
    let h = {
        let room = out
            .get_mut(PREFIX_LEN..PREFIX_LEN + MAX_HEADER_LEN.min(total - PREFIX_LEN))
            .ok_or(PolicyError::BufferTooSmall)?;
        postcard::to_slice(header, room)
            .map_err(|_| PolicyError::MalformedHeader)?
            .len()
    };
    let (prefix, _) = out
        .split_first_chunk_mut::<PREFIX_LEN>()
        .ok_or(PolicyError::BufferTooSmall)?;
    let [magic @ .., version_lo, version_hi, len_lo, len_hi] = prefix;
    *magic = INT8_MAGIC;
    [*version_lo, *version_hi] = INT8_FORMAT_VERSION.to_le_bytes();
    [*len_lo, *len_hi] = (h as u16).to_le_bytes();
    let start = PREFIX_LEN + h + padding(h);
    let end = total - CRC_LEN;
    let body = out.get_mut(start..end).ok_or(PolicyError::ShapeMismatch)?;
    let put_floats = |at: usize, values: &[f32], body: &mut [u8]| -> Result<(), PolicyError> {
        let dst = body
            .get_mut(at..at + 4 * values.len())
            .ok_or(PolicyError::ShapeMismatch)?;
        for (d, v) in dst.chunks_exact_mut(4).zip(values) {
            d.copy_from_slice(&v.to_le_bytes());
        }
        Ok(())
    };
    if let Some((mean, std)) = normaliser {
        put_floats(0, mean, body)?;
        put_floats(4 * mean.len(), std, body)?;
    }
    for (span, layer) in spans.iter().zip(layers) {
        put_floats(span.start, layer.scales, body)?;
        put_floats(span.start + 4 * span.outputs, layer.biases, body)?;
        let weights_at = span.start + 8 * span.outputs;
        let padded = span.padded_inputs();
        for (o, row) in layer.weights.chunks_exact(span.inputs).enumerate() {
            let (g, r) = (o / GROUP_ROWS, o % GROUP_ROWS);
            for (i, &w) in row.iter().enumerate() {
                let (c, k) = (i / CHUNK_INPUTS, i % CHUNK_INPUTS);
                let at = weights_at
                    + g * GROUP_ROWS * padded
                    + c * GROUP_ROWS * CHUNK_INPUTS
                    + r * CHUNK_INPUTS
                    + k;
                *body.get_mut(at).ok_or(PolicyError::ShapeMismatch)? = w as u8;
            }
        }
    }
    let (body, crc_out) = out
        .split_at_mut_checked(end)
        .ok_or(PolicyError::BufferTooSmall)?;
    crc_out.copy_from_slice(&CRC.checksum(body).to_le_bytes());
    Ok(total)
}

fn check_layers(
    header: &PolicyHeader,
    normaliser: Option<(&[f32], &[f32])>,
    layers: &[Int8LayerRef<'_>; 4],
    spans: &[LayerSpan; 4],
) -> Result<(), PolicyError> {
    if let Some((mean, std)) = normaliser {
        let n = header.shape.input as usize;
        if mean.len() != n || std.len() != n {
            return Err(PolicyError::ShapeMismatch);
        }
        if !mean.iter().chain(std).all(|v| v.is_finite()) {
            return Err(PolicyError::NonFiniteParams);
        }
        if std.iter().any(|&s| s <= 0.0) {
            return Err(PolicyError::InvalidNormaliser);
        }
    }
    for (span, layer) in spans.iter().zip(layers) {
        let shaped = layer.scales.len() == span.outputs
            && layer.biases.len() == span.outputs
            && layer.weights.len() == span.outputs * span.inputs;
        if !shaped {
            return Err(PolicyError::ShapeMismatch);
        }
        if !layer
            .scales
            .iter()
            .chain(layer.biases)
            .all(|v| v.is_finite())
        {
            return Err(PolicyError::NonFiniteParams);
        }
        if layer.scales.iter().any(|&s| s < 0.0) || layer.weights.contains(&i8::MIN) {
            return Err(PolicyError::InvalidQuantisation);
        }
    }
    Ok(())
}
