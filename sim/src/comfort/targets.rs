//! The ride-comfort targets the product aims at, and the wheelchair figures they are set against
//! (`docs/design.md`, "Ride comfort").

use super::figures::RideFigures;
use super::ride::RideEnd;

/// What a target bounds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Bound {
    /// The vibration total `a_v` at most this, m/s^2.
    VibrationTotal(f64),
    /// The seat's largest pitch from level at most this, rad.
    SeatPitch(f64),
    /// The peak jerk at most the peak jerk of the named condition's ride.
    JerkAtMostOf(&'static str),
    /// Each axis's `a_w` below the named condition's (the paper's claim, wheeled against walking).
    EveryAxisBelow(&'static str),
}

/// One target: a condition and its bound.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Target {
    /// The condition measured.
    pub condition: &'static str,
    /// The bound.
    pub bound: Bound,
}

const fn target(condition: &'static str, bound: Bound) -> Target {
    Target { condition, bound }
}

/// The targets, each a product requirement: walking on level ground no worse than a manual
/// wheelchair in the community (0.83 m/s^2), on rough ground and stairs better than "very
/// uncomfortable" (1.25), rolling on a class A road "not uncomfortable" (0.315) and on class B
/// within the EU's daily action value (0.5), a smooth floor kept where it is, a transformation
/// gentler than a stop and within 0.5, and the paper's comparison kept.
pub const TARGETS: [Target; 12] = [
    target("walk-flat-0.5", Bound::VibrationTotal(0.8)),
    target("walk-rough-0.5", Bound::VibrationTotal(1.25)),
    target("walk-stairs-up", Bound::VibrationTotal(1.25)),
    target("walk-stairs-down", Bound::VibrationTotal(1.25)),
    target("walk-stairs-up", Bound::SeatPitch(0.2)),
    target("walk-stairs-down", Bound::SeatPitch(0.2)),
    target("roll-smooth-1.0", Bound::VibrationTotal(0.15)),
    target("roll-iso-a-1.0", Bound::VibrationTotal(0.315)),
    target("roll-iso-b-1.0", Bound::VibrationTotal(0.5)),
    target("transform-to-wheeled", Bound::VibrationTotal(0.5)),
    target("transform-to-walking", Bound::VibrationTotal(0.5)),
    target("roll-smooth-0.5", Bound::EveryAxisBelow("walk-flat-0.5")),
];

/// The transformations' jerk bound: at most the stop's from 1.5 m/s (checked beside [`TARGETS`]).
pub const JERK_TARGETS: [Target; 2] = [
    target("transform-to-wheeled", Bound::JerkAtMostOf("roll-stop-1.5")),
    target("transform-to-walking", Bound::JerkAtMostOf("roll-stop-1.5")),
];

/// Wheelchair seat vibration as published, for the report's comparison: `(what, a_w m/s^2)`.
pub const WHEELCHAIR_FIGURES: [(&str, &str); 5] = [
    (
        "wheelchairs at 1 m/s on a smooth wooden test track (US Access Board / University of Pittsburgh, 2014, 76 users, seat-frame z)",
        "0.57",
    ),
    ("the same chairs on outdoor surfaces", "0.73-5.89"),
    (
        "manual-wheelchair users over a day in the community (Garcia-Mendez et al., J Spinal Cord Med 2013)",
        "0.83 +- 0.17",
    ),
    (
        "EU whole-body vibration directive 2002/44/EC, daily exposure action value A(8)",
        "0.5",
    ),
    ("ISO 2631-1 Annex C, 'not uncomfortable' below", "0.315"),
];

/// A target's measured value and whether it is met, from the figures of its condition (the mean
/// over the seeds; `None` when a condition it needs was not run). A condition a ride of which fell,
/// stopped or ran out of time before the end of its record does not meet its target, whatever its
/// figures: a short record's vibration says nothing of the ride.
pub fn check(
    target: &Target,
    mean: &dyn Fn(&str) -> Option<RideFigures>,
) -> Option<(String, bool)> {
    let own = mean(target.condition)?;
    let (text, met) = measure(target, &own, mean)?;
    Some(if own.end == RideEnd::Done {
        (text, met)
    } else {
        (
            format!("{text}; a ride ended {:?} before its record's end", own.end),
            false,
        )
    })
}

/// The value a target bounds, and whether it is within the bound.
fn measure(
    target: &Target,
    own: &RideFigures,
    mean: &dyn Fn(&str) -> Option<RideFigures>,
) -> Option<(String, bool)> {
    Some(match target.bound {
        Bound::VibrationTotal(limit) => {
            let v = own.exposure.total_m_s2;
            (format!("a_v {v:.3} m/s^2 (at most {limit})"), v <= limit)
        }
        Bound::SeatPitch(limit) => {
            let v = own.max_roll_pitch_rad[1];
            (
                format!("seat pitch {v:.3} rad (at most {limit})"),
                v <= limit,
            )
        }
        Bound::JerkAtMostOf(other) => {
            let reference = mean(other)?.peak_jerk_m_s3;
            let v = own.peak_jerk_m_s3;
            (
                format!("peak jerk {v:.1} m/s^3 (at most {other}'s {reference:.1})"),
                v <= reference,
            )
        }
        Bound::EveryAxisBelow(other) => {
            let reference = mean(other)?;
            let own_axes = own.exposure.axes.map(|a| a.rms_m_s2);
            let other_axes = reference.exposure.axes.map(|a| a.rms_m_s2);
            (
                format!(
                    "a_w x/y/z {:.3}/{:.3}/{:.3} against {other}'s {:.3}/{:.3}/{:.3}",
                    own_axes[0],
                    own_axes[1],
                    own_axes[2],
                    other_axes[0],
                    other_axes[1],
                    other_axes[2]
                ),
                own_axes.iter().zip(&other_axes).all(|(a, b)| a < b),
            )
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ride(condition: &'static str, end: RideEnd, total_m_s2: f64) -> RideFigures {
        RideFigures {
            condition,
            seed: 1,
            end,
            duration_s: 1.0,
            mean_speed_m_s: 0.5,
            exposure: crate::comfort::iso2631::SeatExposure {
                total_m_s2,
                ..Default::default()
            },
            comfort: "",
            needs_additional_methods: false,
            peak_jerk_m_s3: 0.0,
            max_roll_pitch_rad: [0.0; 2],
        }
    }

    #[test]
    fn a_ride_that_did_not_end_its_record_does_not_meet_its_target() {
        let target = target("walk-stairs-down", Bound::VibrationTotal(1.25));
        let done = |c: &str| {
            (c == "walk-stairs-down").then(|| ride("walk-stairs-down", RideEnd::Done, 0.9))
        };
        assert_eq!(check(&target, &done).map(|(_, met)| met), Some(true));
        // A fall before the record began leaves it empty: 0 m/s^2, and not met.
        let fell = |c: &str| {
            (c == "walk-stairs-down").then(|| ride("walk-stairs-down", RideEnd::Fell, 0.0))
        };
        let (text, met) = check(&target, &fell).unwrap();
        assert!(!met && text.contains("Fell"), "{text}");
        let stopped = |c: &str| {
            (c == "walk-stairs-down").then(|| ride("walk-stairs-down", RideEnd::Stopped, 0.1))
        };
        assert_eq!(check(&target, &stopped).map(|(_, met)| met), Some(false));
    }
}
