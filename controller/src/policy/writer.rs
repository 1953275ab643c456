//! Writing policy files (used by `train` and by the fixture generator); allocation-free.

use super::file::{
    CRC, CRC_LEN, FORMAT_VERSION, MAGIC, MAX_HEADER_LEN, PREFIX_LEN, PolicyError, PolicyHeader,
    padding,
};

fn header_len(header: &PolicyHeader) -> Result<usize, PolicyError> {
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
        if params[n..2 * n].iter().any(|&s| s <= 0.0) {
            return Err(PolicyError::InvalidNormaliser);
        }
    }
    let total = encoded_len(header)?;
    let out = out.get_mut(..total).ok_or(PolicyError::BufferTooSmall)?;
    out.fill(0);
    out[..4].copy_from_slice(&MAGIC);
    out[4..6].copy_from_slice(&FORMAT_VERSION.to_le_bytes());
    let h = postcard::to_slice(
        header,
        &mut out[PREFIX_LEN..PREFIX_LEN + MAX_HEADER_LEN.min(total - PREFIX_LEN)],
    )
    .map_err(|_| PolicyError::MalformedHeader)?
    .len();
    out[6..8].copy_from_slice(&(h as u16).to_le_bytes());
    let start = PREFIX_LEN + h + padding(h);
    for (dst, p) in out[start..].chunks_exact_mut(4).zip(params) {
        dst.copy_from_slice(&p.to_le_bytes());
    }
    let end = total - CRC_LEN;
    let crc = CRC.checksum(&out[..end]);
    out[end..].copy_from_slice(&crc.to_le_bytes());
    Ok(total)
}
