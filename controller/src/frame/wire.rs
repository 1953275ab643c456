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
    /// The input decodes, but is not the value's one encoding (an overlong varint, say): a frame has
    /// exactly one wire form, so two different byte strings never carry the same frame.
    NonCanonical,
}

impl fmt::Display for WireError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            WireError::BufferTooSmall => "output buffer too small",
            WireError::Truncated => "input truncated",
            WireError::Malformed => "malformed encoding",
            WireError::TrailingBytes => "trailing bytes after frame",
            WireError::NonCanonical => "not the canonical encoding",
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

/// Decodes exactly one value from `bytes`; trailing bytes are an error, and so are bytes that are
/// not the value's own encoding (postcard's decoder also accepts overlong varints).
pub(crate) fn decode<'de, T: serde::Deserialize<'de> + serde::Serialize>(
    bytes: &'de [u8],
) -> Result<T, WireError> {
    let value = match postcard::take_from_bytes(bytes) {
        Ok((value, [])) => value,
        Ok(_) => return Err(WireError::TrailingBytes),
        Err(postcard::Error::DeserializeUnexpectedEnd) => return Err(WireError::Truncated),
        Err(_) => return Err(WireError::Malformed),
    };
    match postcard::serialize_with_flavor(
        &value,
        Compare {
            expected: bytes,
            at: 0,
        },
    ) {
        Ok(()) => Ok(value),
        Err(_) => Err(WireError::NonCanonical),
    }
}

/// A postcard output that writes nothing and fails at the first byte that differs from `expected`
/// (or at its end): re-encoding a decoded value against its input without a buffer.
struct Compare<'a> {
    expected: &'a [u8],
    at: usize,
}

impl postcard::ser_flavors::Flavor for Compare<'_> {
    type Output = ();

    fn try_push(&mut self, data: u8) -> postcard::Result<()> {
        match self.expected.get(self.at) {
            Some(&b) if b == data => {
                self.at += 1;
                Ok(())
            }
            _ => Err(postcard::Error::SerializeBufferFull),
        }
    }

    fn finalize(self) -> postcard::Result<()> {
        if self.at == self.expected.len() {
            Ok(())
        } else {
            Err(postcard::Error::SerializeBufferFull)
        }
    }
}
