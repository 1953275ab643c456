//! Writing policy files (used by `train` and by the fixture generator); allocation-free.

use super::file::{
    CRC, CRC_LEN, FORMAT_VERSION, MAGIC, MAX_HEADER_LEN, PREFIX_LEN, PolicyError, PolicyHeader,
    padding,
};

/// The length of `header` encoded (every policy file's, f32 or int8).
pub(crate) fn header_len(header: &PolicyHeader) -> Result<usize, PolicyError> {
    let mut scratch = [0u8; MAX_HEADER_LEN];
    postcard::to_slice(header, &mut scratch)
        .map(|s| s.len())
        .map_err(|_| PolicyError::MalformedHeader)
}

/// Length in bytes of the file [`encode_policy`] writes for `header`.
pub fn encoded_len(header: &PolicyHeader) -> Result<usize, PolicyError> {
    let h = header_len(header)?;
    Ok(PREFIX_LEN + h + padding(h) + 4 * header.param_count() + CRC_LEN)
}

/// Writes a policy file for `header` and `params` (normaliser first if the header says so, then the
/// layers) into `out`; returns the number of bytes written. Refuses, with the error the reader would
/// give, a header that breaks the contract, non-finite parameters, or a non-positive normaliser std,
/// so every file it writes parses.
pub fn encode_policy(
    header: &PolicyHeader,
    params: &[f32],
    out: &mut [u8],
) -> Result<usize, PolicyError> {
    header.check_contract()?;
    if params.len() != header.param_count() {
        return Err(PolicyError::ShapeMismatch);
    }
    if params.iter().any(|p| !p.is_finite()) {
        return Err(PolicyError::NonFiniteParams);
    }
    if header.normaliser {
        let n = header.shape.input as usize;
        let std = params.get(n..2 * n).ok_or(PolicyError::ShapeMismatch)?;
        if std.iter().any(|&s| s <= 0.0) {
            return Err(PolicyError::InvalidNormaliser);
        }
    }
    let total = encoded_len(header)?;
    let out = out.get_mut(..total).ok_or(PolicyError::BufferTooSmall)?;
    out.fill(0);
    let (prefix, rest) = out
        .split_first_chunk_mut::<PREFIX_LEN>()
        .ok_or(PolicyError::BufferTooSmall)?;
    let header_room = rest
        .get_mut(..MAX_HEADER_LEN.min(total.saturating_sub(PREFIX_LEN)))
        .ok_or(PolicyError::BufferTooSmall)?;
    let h = postcard::to_slice(header, header_room)
        .map_err(|_| PolicyError::MalformedHeader)?
        .len();
    let [magic @ .., version_lo, version_hi, len_lo, len_hi] = prefix;
    *magic = MAGIC;
    [*version_lo, *version_hi] = FORMAT_VERSION.to_le_bytes();
    [*len_lo, *len_hi] = (h as u16).to_le_bytes();
    let start = PREFIX_LEN + h + padding(h);
    let end = total
        .checked_sub(CRC_LEN)
        .ok_or(PolicyError::BufferTooSmall)?;
    let params_out = out.get_mut(start..end).ok_or(PolicyError::ShapeMismatch)?;
    for (dst, p) in params_out.chunks_exact_mut(4).zip(params) {
        dst.copy_from_slice(&p.to_le_bytes());
    }
    let (body, crc_out) = out
        .split_at_mut_checked(end)
        .ok_or(PolicyError::BufferTooSmall)?;
    let crc = CRC.checksum(body);
    let crc_out: &mut [u8; CRC_LEN] = crc_out
        .try_into()
        .map_err(|_| PolicyError::BufferTooSmall)?;
    *crc_out = crc.to_le_bytes();
    Ok(total)
}
