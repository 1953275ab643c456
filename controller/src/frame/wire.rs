//! postcard encoding shared by the frame types.

use core::fmt;

/// Why bytes could not be turned into a frame, or a frame into bytes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum WireError {
    /// The output buffer is smaller than the encoding.
    BufferTooSmall,
    /// The input ended before the frame did.
    Truncated,
    /// The input is not a valid encoding (bad varint, bad enum tag, bad bool, ...).
    Malformed,
    /// The input holds bytes after a complete frame.
    TrailingBytes,
}

impl fmt::Display for WireError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            WireError::BufferTooSmall => "output buffer too small",
            WireError::Truncated => "input truncated",
            WireError::Malformed => "malformed encoding",
            WireError::TrailingBytes => "trailing bytes after frame",
        })
    }
}

impl core::error::Error for WireError {}

/// Encodes `value` into `buf`, returning the used prefix.
pub(crate) fn encode<'b, T: serde::Serialize>(
    value: &T,
    buf: &'b mut [u8],
) -> Result<&'b mut [u8], WireError> {
    postcard::to_slice(value, buf).map_err(|e| match e {
        postcard::Error::SerializeBufferFull => WireError::BufferTooSmall,
        _ => WireError::Malformed,
    })
}

/// Decodes exactly one value from `bytes`; trailing bytes are an error.
pub(crate) fn decode<'de, T: serde::Deserialize<'de>>(bytes: &'de [u8]) -> Result<T, WireError> {
    match postcard::take_from_bytes(bytes) {
        Ok((value, [])) => Ok(value),
        Ok(_) => Err(WireError::TrailingBytes),
        Err(postcard::Error::DeserializeUnexpectedEnd) => Err(WireError::Truncated),
        Err(_) => Err(WireError::Malformed),
    }
}
