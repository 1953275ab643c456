//! Time as integer microseconds, passed in by the caller (the controller never reads a clock).
//!
//! Modelled on `smoltcp::time`: newtypes with unit-named constructors, so a millisecond can never be
//! mistaken for a microsecond.

use core::ops::{Add, Sub};

/// A point in time, microseconds since an arbitrary epoch chosen by the caller (boot, sim start).
#[derive(
    Clone,
    Copy,
    Debug,
    Default,
    PartialEq,
    Eq,
    PartialOrd,
    Ord,
    Hash,
    serde::Serialize,
    serde::Deserialize,
)]
pub struct Instant {
    micros: u64,
}

/// A span of time in microseconds.
#[derive(
    Clone,
    Copy,
    Debug,
    Default,
    PartialEq,
    Eq,
    PartialOrd,
    Ord,
    Hash,
    serde::Serialize,
    serde::Deserialize,
)]
pub struct Duration {
    micros: u64,
}

impl Instant {
    /// The epoch.
    pub const ZERO: Instant = Instant { micros: 0 };
    /// From microseconds since the epoch.
    pub const fn from_micros(micros: u64) -> Self {
        Self { micros }
    }
    /// From milliseconds since the epoch (saturating).
    pub const fn from_millis(millis: u64) -> Self {
        Self {
            micros: millis.saturating_mul(1000),
        }
    }
    /// Microseconds since the epoch.
    pub const fn total_micros(self) -> u64 {
        self.micros
    }
    /// Time elapsed since `earlier`, or `None` if `earlier` is later than `self`.
    pub const fn checked_since(self, earlier: Instant) -> Option<Duration> {
        match self.micros.checked_sub(earlier.micros) {
            Some(micros) => Some(Duration { micros }),
            None => None,
        }
    }
}

impl Duration {
    /// Zero length.
    pub const ZERO: Duration = Duration { micros: 0 };
    /// From microseconds.
    pub const fn from_micros(micros: u64) -> Self {
        Self { micros }
    }
    /// From milliseconds (saturating).
    pub const fn from_millis(millis: u64) -> Self {
        Self {
            micros: millis.saturating_mul(1000),
        }
    }
    /// Length in microseconds.
    pub const fn total_micros(self) -> u64 {
        self.micros
    }
    /// Length in seconds, as `f32` (exact below about 16 s, then rounded to f32).
    pub fn as_secs_f32(self) -> f32 {
        self.micros as f32 * 1e-6
    }
}

impl Add<Duration> for Instant {
    type Output = Instant;
    fn add(self, rhs: Duration) -> Instant {
        Instant {
            micros: self.micros.saturating_add(rhs.micros),
        }
    }
}

impl Sub<Instant> for Instant {
    type Output = Duration;
    /// Saturates at zero when `rhs` is later.
    fn sub(self, rhs: Instant) -> Duration {
        Duration {
            micros: self.micros.saturating_sub(rhs.micros),
        }
    }
}

impl Add for Duration {
    type Output = Duration;
    fn add(self, rhs: Duration) -> Duration {
        Duration {
            micros: self.micros.saturating_add(rhs.micros),
        }
    }
}

/// Saturating: a longer duration subtracted gives zero.
impl Sub for Duration {
    type Output = Duration;
    fn sub(self, rhs: Duration) -> Duration {
        Duration {
            micros: self.micros.saturating_sub(rhs.micros),
        }
    }
}

/// The control period: 50 Hz policy (REFERENCE 5.1: dt 0.005 s x decimation 4).
pub const CONTROL_PERIOD: Duration = Duration::from_micros(20_000);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arithmetic_saturates_instead_of_wrapping() {
        let t = Instant::from_millis(5);
        assert_eq!((t - Instant::from_millis(7)).total_micros(), 0);
        assert_eq!(t.checked_since(Instant::from_millis(7)), None);
        assert_eq!(
            t.checked_since(Instant::from_millis(2)),
            Some(Duration::from_millis(3))
        );
        assert_eq!(
            Instant::from_micros(u64::MAX) + Duration::from_micros(1),
            Instant::from_micros(u64::MAX)
        );
    }
}
