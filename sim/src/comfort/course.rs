//! The long course's ride, area by area (`docs/design.md`, "Ride comfort"): the seat accelerometer
//! over each area's stretch driven by the area's own mode's policy, its start from standing and its
//! stop before the next threshold included, the transformations left out (the protocol measures
//! them on their own). What a rider feels between two mode switches of `sim --scenario course`.

use controller::layout::LocomotionMode;
use controller::mode::ModeState;
use sim_core::closed_loop::TraceRow;
use sim_core::seat::SeatSample;
use sim_core::terrain::COURSE_AREAS;

use crate::course::area_at;

use super::figures::peak_jerk;
use super::iso2631::SeatExposure;
use super::ride::SETTLE_S;

/// The shortest stretch whose figures are given, s: ISO 2631-1's running r.m.s. needs a second,
/// and a run that ends (falls, stops) just inside an area has nothing to say about it.
pub const MIN_AREA_RIDE_S: f64 = 3.0;

/// One area's ride.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct AreaRide {
    /// Index into the course's areas (0: the start, wheeled).
    pub area: usize,
    /// The area's mode.
    pub mode: LocomotionMode,
    /// Length of the stretch, s.
    pub duration_s: f64,
    /// Its distance along the course, m (the base's progress along y).
    pub distance_m: f32,
    /// ISO 2631-1's weighted r.m.s. per axis x, y, z (`W_d`, `W_d`, `W_k`), m/s^2.
    pub a_w_m_s2: [f64; 3],
    /// The vibration total, m/s^2.
    pub a_v_m_s2: f64,
    /// The largest jerk, m/s^3 ([`peak_jerk`]).
    pub peak_jerk_m_s3: f64,
}

/// Each area's ride of a course run: `rows` its trace, `seat[i]` the seat's samples taken in tick
/// `i`, at `sample_rate_hz`. An area's stretch is its longest run of ticks with the base inside it
/// and the controller driving its mode's policy, from [`SETTLE_S`] into the run on; areas with a
/// stretch under [`MIN_AREA_RIDE_S`] are left out.
pub fn area_rides(
    rows: &[TraceRow],
    seat: &[Vec<SeatSample>],
    sample_rate_hz: f64,
) -> Vec<AreaRide> {
    let in_area = |r: &TraceRow| {
        let area = area_at(r.base_m[1]);
        let mode = COURSE_AREAS[area].mode;
        (r.t_s >= SETTLE_S && r.status.state == ModeState::of(mode)).then_some(area)
    };
    // The longest run of ticks per area: (first tick, past-the-end tick).
    let mut longest = vec![(0usize, 0usize); COURSE_AREAS.len()];
    let mut i = 0;
    while i < rows.len() {
        let Some(area) = in_area(&rows[i]) else {
            i += 1;
            continue;
        };
        let start = i;
        while i < rows.len() && in_area(&rows[i]) == Some(area) {
            i += 1;
        }
        if i - start > longest[area].1 - longest[area].0 {
            longest[area] = (start, i);
        }
    }
    longest
        .iter()
        .enumerate()
        .filter_map(|(area, &(a, b))| {
            let samples: Vec<&SeatSample> = seat.get(a..b)?.iter().flatten().collect();
            let duration_s = samples.len() as f64 / sample_rate_hz;
            if duration_s < MIN_AREA_RIDE_S {
                return None;
            }
            let axes: [Vec<f64>; 3] = std::array::from_fn(|k| {
                samples
                    .iter()
                    .map(|s| f64::from(s.specific_force_m_s2[k]))
                    .collect()
            });
            let exposure = SeatExposure::of(&axes, sample_rate_hz);
            Some(AreaRide {
                area,
                mode: COURSE_AREAS[area].mode,
                duration_s,
                distance_m: rows[b - 1].base_m[1] - rows[a].base_m[1],
                a_w_m_s2: exposure.axes.map(|x| x.rms_m_s2),
                a_v_m_s2: exposure.total_m_s2,
                peak_jerk_m_s3: peak_jerk(&axes, sample_rate_hz),
            })
        })
        .collect()
}
