//! The ride-comfort protocol (`sim::comfort`) with the shipped student: what each kind of ride
//! records, that it records at the physics rate, that a ride repeats bit for bit, the paper's
//! comparison (rolling rides more smoothly than walking), and the transformations' ride; and the
//! walking expert's flat walk.

use sim::comfort::protocol::named;
use sim::comfort::{Ride, RideEnd, RideFigures, RideOptions, ride};
use sim::scenario::Driver;
use sim_core::policy_io::{PolicyData, default_policy_path};
use sim_core::robot::{RobotModel, default_urdf_path};

fn ride_named(name: &str, options: &RideOptions) -> Ride {
    let model = RobotModel::from_urdf_file(&default_urdf_path()).expect("the fixture's URDF");
    let policy = PolicyData::load(&default_policy_path().0).expect("the shipped student");
    ride(
        &model,
        &policy,
        named(name).expect("a protocol condition"),
        options,
    )
}

fn short() -> RideOptions {
    RideOptions {
        record_s: 10.0,
        ..RideOptions::default()
    }
}

#[test]
fn a_steady_ride_records_its_length_at_the_physics_rate() {
    let r = ride_named("roll-smooth-1.0", &short());
    assert_eq!(r.end, RideEnd::Done);
    assert_eq!(r.sample_rate_hz, 200.0);
    // 10 s of 20 ms ticks, four physics steps each.
    assert_eq!(r.samples.len(), 500 * 4);
    assert!(
        (r.window_s[1] - r.window_s[0] - 10.0).abs() < 1e-9,
        "{:?}",
        r.window_s
    );
    // The record starts after the settle and the run-up.
    assert!((r.window_s[0] - 6.0).abs() < 1e-9, "{:?}", r.window_s);
    assert!(
        (0.9..1.05).contains(&r.mean_speed_m_s),
        "{}",
        r.mean_speed_m_s
    );
}

#[test]
fn rolling_rides_more_smoothly_than_walking_on_every_axis() {
    let roll = RideFigures::of(&ride_named("roll-smooth-0.5", &short()));
    let walk = RideFigures::of(&ride_named("walk-flat-0.5", &short()));
    assert_eq!((roll.end, walk.end), (RideEnd::Done, RideEnd::Done));
    for k in 0..3 {
        let (r, w) = (
            roll.exposure.axes[k].rms_m_s2,
            walk.exposure.axes[k].rms_m_s2,
        );
        assert!(r < w, "axis {k}: rolling {r}, walking {w}");
    }
    assert!(walk.exposure.total_m_s2 > 0.3, "{walk:?}");
}

#[test]
fn the_walking_expert_walks_flat_ground_within_the_comfort_target() {
    // Its swings clear flat ground by 4 cm (`GaitParams::flat_step_height_m`): the swing legs'
    // reaction at the trot's 5.6 Hz is most of what the seat feels, and with the 8 cm it keeps
    // near steps its flat walk gave 1.5 m/s^2.
    let options = RideOptions {
        driver: Driver::WalkingExpert,
        ..short()
    };
    let walk = RideFigures::of(&ride_named("walk-flat-0.5", &options));
    assert_eq!(walk.end, RideEnd::Done);
    assert!(walk.exposure.total_m_s2 < 0.8, "{walk:?}");
}

#[test]
fn a_ride_repeats_bit_for_bit_and_a_road_differs_by_seed() {
    let a = RideFigures::of(&ride_named("roll-iso-b-1.0", &short()));
    let b = RideFigures::of(&ride_named("roll-iso-b-1.0", &short()));
    assert_eq!(a, b);
    let other = RideOptions { seed: 2, ..short() };
    let c = RideFigures::of(&ride_named("roll-iso-b-1.0", &other));
    assert_ne!(a.exposure.total_m_s2, c.exposure.total_m_s2);
    // A class B road at 1 m/s shakes the seat more than a smooth floor does.
    let smooth = RideFigures::of(&ride_named("roll-smooth-1.0", &short()));
    assert!(a.exposure.total_m_s2 > 2.0 * smooth.exposure.total_m_s2);
}

#[test]
fn a_transformation_is_recorded_from_its_request_to_a_second_after_the_new_mode() {
    let r = ride_named("transform-to-wheeled", &RideOptions::default());
    assert_eq!(r.end, RideEnd::Done);
    // Requested 3 s into the ride; the transformation takes a few seconds.
    assert!((r.window_s[0] - 3.0).abs() < 1e-9, "{:?}", r.window_s);
    let length = r.window_s[1] - r.window_s[0];
    assert!((2.0..10.0).contains(&length), "{length}");
}

#[test]
fn both_transformations_ride_below_eight_tenths_of_a_metre_per_second_squared() {
    // 0.80 to wheeled and 0.86 to walking with braked wheels, no load shift and no sag offsets;
    // 0.66 and 0.58 with them (`docs/design.md`, "Transformation"), with the student shipped until
    // 2026-12-25; with the current one 0.76 to wheeled (its walking stands less still before the
    // settle).
    for name in ["transform-to-wheeled", "transform-to-walking"] {
        let f = RideFigures::of(&ride_named(name, &RideOptions::default()));
        assert_eq!(f.end, RideEnd::Done);
        assert!(f.exposure.total_m_s2 < 0.8, "{name}: {f:?}");
        assert!(f.peak_jerk_m_s3 < 90.0, "{name}: {f:?}");
    }
}

#[test]
fn a_stop_is_recorded_from_two_seconds_before_its_request_to_five_after() {
    let r = ride_named("roll-stop-1.5", &RideOptions::default());
    assert_eq!(r.end, RideEnd::Done);
    assert!(
        (r.window_s[1] - r.window_s[0] - 7.0).abs() < 1e-9,
        "{:?}",
        r.window_s
    );
    // It ends still: the last second's forward specific force is the ramp's, then nothing.
    let f = RideFigures::of(&r);
    assert!(
        f.peak_jerk_m_s3 > 0.0 && f.exposure.axes[0].rms_m_s2 > 0.05,
        "{f:?}"
    );
}

#[test]
fn a_climb_is_recorded_between_the_flights_foot_and_the_landing() {
    let r = ride_named("walk-stairs-up", &RideOptions::default());
    assert_eq!(r.end, RideEnd::Done, "{r:?}");
    let f = RideFigures::of(&r);
    // Eight 0.18 m risers on 0.28 m treads: the seat pitches up with the flight.
    assert!(f.max_roll_pitch_rad[1] > 0.2, "{f:?}");
    assert!(f.duration_s > 3.0, "{f:?}");
}

#[test]
fn the_courses_wheeled_areas_ride_not_uncomfortably_with_their_starts_and_stops() {
    use controller::layout::LocomotionMode;
    use sim::scenario::{RunOptions, ScenarioKind, run};
    let model = RobotModel::from_urdf_file(&default_urdf_path()).expect("the fixture's URDF");
    let policy = PolicyData::load(&default_policy_path().0).expect("the shipped student");
    let result = run(
        ScenarioKind::Course,
        &model,
        &policy,
        &RunOptions::default(),
    );
    let course = result.summary.course.expect("a course summary");
    let wheeled: Vec<_> = course
        .ride
        .iter()
        .filter(|r| r.mode == LocomotionMode::Wheeled)
        .collect();
    // Seed 1 reaches the goal: the first area and the three between walking areas (the last is
    // shorter than the measure's 3 s).
    assert_eq!(
        wheeled.iter().map(|r| r.area).collect::<Vec<_>>(),
        [0, 2, 4, 6],
        "{course:?}"
    );
    for r in &wheeled {
        // Each rolls most of its 6 m area from standing to standing (the first from 2 s into the
        // run to its stop, 1 m short of the first walking area: 2.5 m).
        assert!(r.distance_m > 2.0 && r.distance_m < 6.0, "{r:?}");
        // 0.43-0.51 m/s^2 with the fail-safe's 1 m/s^2 for every command; 0.10-0.31 with the
        // rider's ramp (`docs/design.md`, "Command ramp").
        assert!(r.a_v_m_s2 < 0.315, "{r:?}");
    }
    for r in course
        .ride
        .iter()
        .filter(|r| r.mode == LocomotionMode::Walking)
    {
        assert!(r.a_v_m_s2 > 1.0, "walking rides worse than rolling: {r:?}");
    }
}
