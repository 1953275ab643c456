//! Bounding a value without a panic path.

/// `x` within `[lo, hi]`: `max` then `min`, as `f32::clamp` does for ordered finite bounds but
/// without its panic on a NaN or reversed bound (a mis-configured limit must not panic the
/// controller; the link-time check of ARCHITECTURE 5 would fail on it). A NaN `x` gives `lo`.
pub(crate) fn within(x: f32, lo: f32, hi: f32) -> f32 {
    x.max(lo).min(hi)
}
