//! The int8 policy file: the f32 file's frame and contract around quantised parameters.
//!
//! # Layout (all integers little-endian)
//! ```text
//! offset        size        field
//! 0             4           magic b"TQW8"
//! 4             2           int8 format version (INT8_FORMAT_VERSION)
//! 6             2           header length H
//! 8             H           postcard(PolicyHeader): the same contract as an f32 file's
//! 8 + H         P           zero padding so that the parameters start at a multiple of 4
//! 8 + H + P     ...         [normaliser mean, std: f32 x input each,]
//!                           then per layer: its rows' weight scales (f32 x OUT), its biases
//!                           (f32 x OUT), its weights (int8 x OUT x padded inputs, in the groups
//!                           of `policy::int8`'s module docs)
//! end - 4       4           CRC-32 (IEEE 802.3) of every byte before it
//! ```
//! Every part is a multiple of 4 bytes (outputs come in fours, padded inputs in eights), so a
//! firmware reads the parameters in place from flash.
//!
//! # Contract
//! [`Int8PolicyFile::parse`] never panics. It returns `Ok` only for a complete, intact (CRC) file
//! of this int8 format version, whose header passes [`PolicyHeader::check_contract`] as an f32
//! file's must, with finite scales, biases and normaliser, scales of at least 0, a positive
//! normaliser scale, no weight of -128, and zeros in every padded input's weights.

use super::layer::padded_inputs;
use super::{CHUNK_INPUTS, GROUP_ROWS};
use crate::policy::file::{Frame, PolicyError, PolicyHeader, parse_frame};

/// First four bytes of every int8 policy file (an f32 file's are `b"TQWP"`).
pub const INT8_MAGIC: [u8; 4] = *b"TQW8";
/// The one int8 format version this controller reads.
pub const INT8_FORMAT_VERSION: u16 = 1;

/// The byte ranges of one layer's parts within the parameters.
#[derive(Clone, Copy, Debug)]
pub(crate) struct LayerSpan {
    pub(crate) inputs: usize,
    pub(crate) outputs: usize,
    /// Where the layer starts; its scales, biases and weights follow each other.
    pub(crate) start: usize,
}

impl LayerSpan {
    pub(crate) const fn padded_inputs(&self) -> usize {
        padded_inputs(self.inputs)
    }
    pub(crate) const fn bytes(&self) -> usize {
        8 * self.outputs + self.outputs * self.padded_inputs()
    }
}

/// The layers' spans and the parameters' total bytes for `header`, or `None` if a size
/// overflows or an output size is not a multiple of 4.
pub(crate) fn spans(header: &PolicyHeader) -> Option<([LayerSpan; 4], usize)> {
    let dims = header.shape.dims();
    let mut at = if header.normaliser {
        dims[0].checked_mul(8)?
    } else {
        0
    };
    let mut spans = [LayerSpan {
        inputs: 0,
        outputs: 0,
        start: 0,
    }; 4];
    for (span, w) in spans.iter_mut().zip(dims.windows(2)) {
        let &[inputs, outputs] = w else { return None };
        if outputs == 0 || !outputs.is_multiple_of(GROUP_ROWS) || inputs == 0 {
            return None;
        }
        *span = LayerSpan {
            inputs,
            outputs,
            start: at,
        };
        let weights = outputs.checked_mul(inputs.checked_next_multiple_of(2 * CHUNK_INPUTS)?)?;
        at = at
            .checked_add(outputs.checked_mul(8)?)?
            .checked_add(weights)?;
    }
    Some((spans, at))
}

/// An int8 policy file that passed every check of the module docs, borrowing its bytes.
#[derive(Clone, Copy, Debug)]
pub struct Int8PolicyFile<'a> {
    header: PolicyHeader,
    params: &'a [u8],
    checksum: u32,
}

impl<'a> Int8PolicyFile<'a> {
    /// Whether `bytes` starts as an int8 policy file does (its magic), to choose a parser.
    pub fn is_int8(bytes: &[u8]) -> bool {
        bytes.starts_with(&INT8_MAGIC)
    }

    /// Parses and checks `bytes` (see the module docs).
    pub fn parse(bytes: &'a [u8]) -> Result<Self, PolicyError> {
        let Frame {
            header,
            params,
            checksum: stored,
        } = parse_frame(bytes, INT8_MAGIC, INT8_FORMAT_VERSION, |h| {
            spans(h).map(|(_, n)| n)
        })?;
        let (layers, _) = spans(&header).ok_or(PolicyError::ShapeMismatch)?;
        header.check_contract()?;
        check_params(&header, &layers, params)?;
        Ok(Self {
            header,
            params,
            checksum: stored,
        })
    }

    /// The file's stored CRC-32 (what identifies it, as for an f32 file).
    pub fn checksum(&self) -> u32 {
        self.checksum
    }

    /// The checked header.
    pub fn header(&self) -> &PolicyHeader {
        &self.header
    }

    /// The parameters' bytes (the module docs' layout), 4-aligned relative to the file's start.
    pub fn params_bytes(&self) -> &'a [u8] {
        self.params
    }
}

fn le_floats(bytes: &[u8]) -> impl Iterator<Item = f32> + '_ {
    bytes
        .chunks_exact(4)
        .filter_map(|c| <[u8; 4]>::try_from(c).ok())
        .map(f32::from_le_bytes)
}

fn check_params(
    header: &PolicyHeader,
    layers: &[LayerSpan; 4],
    params: &[u8],
) -> Result<(), PolicyError> {
    if header.normaliser {
        let n = header.shape.input as usize;
        let (Some(mean), Some(std)) = (params.get(..4 * n), params.get(4 * n..8 * n)) else {
            return Err(PolicyError::Truncated);
        };
        if !le_floats(mean).chain(le_floats(std)).all(f32::is_finite) {
            return Err(PolicyError::NonFiniteParams);
        }
        if le_floats(std).any(|s| s <= 0.0) {
            return Err(PolicyError::InvalidNormaliser);
        }
    }
    for span in layers {
        let floats_end = span.start + 8 * span.outputs;
        let (Some(floats), Some(weights)) = (
            params.get(span.start..floats_end),
            params.get(floats_end..span.start + span.bytes()),
        ) else {
            return Err(PolicyError::Truncated);
        };
        if !le_floats(floats).all(f32::is_finite) {
            return Err(PolicyError::NonFiniteParams);
        }
        let scales = floats.get(..4 * span.outputs).unwrap_or_default();
        if le_floats(scales).any(|s| s < 0.0) {
            return Err(PolicyError::InvalidQuantisation);
        }
        if weights.contains(&0x80) {
            return Err(PolicyError::InvalidQuantisation);
        }
        // The padded inputs' weights: in each group's last chunks, past `inputs`.
        let padded = span.padded_inputs();
        let group_bytes = GROUP_ROWS * padded;
        let first_pad_chunk = span.inputs / CHUNK_INPUTS;
        for group in weights.chunks_exact(group_bytes) {
            let blocks = group.chunks_exact(GROUP_ROWS * CHUNK_INPUTS);
            for (c, block) in blocks.enumerate().skip(first_pad_chunk) {
                for row in block.chunks_exact(CHUNK_INPUTS) {
                    for (k, &w) in row.iter().enumerate() {
                        if c * CHUNK_INPUTS + k >= span.inputs && w != 0 {
                            return Err(PolicyError::InvalidQuantisation);
                        }
                    }
                }
            }
        }
    }
    Ok(())
}
