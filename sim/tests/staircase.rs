//! The staircase scenario (`sim --scenario staircase`): the privileged walking expert climbs and
//! descends a flight of building stairs, the run is timed flight by flight, and a batch gives the
//! same table on any thread count.

use sim::scenario::{Driver, RunOptions, ScenarioKind, run};
use sim::staircase::batch::run_staircase_batch;
use sim::staircase::{FlightPhase, StaircaseEnd, StaircaseOptions};
use sim_core::policy_io::{PolicyData, fixture_policy};
use sim_core::robot::{RobotModel, default_urdf_path};

fn setup() -> (RobotModel, PolicyData) {
    let model = RobotModel::from_urdf_file(&default_urdf_path()).unwrap();
    let policy = PolicyData::load(&fixture_policy("student.postcard")).unwrap();
    (model, policy)
}

fn expert_on(riser_m: f32, tread_m: f32, seed: u64) -> RunOptions {
    RunOptions {
        seed,
        staircase: StaircaseOptions {
            riser_m,
            tread_m,
            ..StaircaseOptions::default()
        },
        driver: Driver::WalkingExpert,
        ..RunOptions::default()
    }
}

#[test]
fn the_expert_climbs_and_descends_a_flight_of_0_18_m_risers() {
    let (model, policy) = setup();
    for seed in [1, 2] {
        let result = run(
            ScenarioKind::Staircase,
            &model,
            &policy,
            &expert_on(0.18, 0.28, seed),
        );
        let s = result.summary;
        let o = s.staircase.expect("a staircase outcome");
        assert_eq!(o.end, StaircaseEnd::Exit, "seed {seed}: {o:?}");
        assert!(!s.fell());
        // Both flights timed: eight risers (seven 0.28 m treads and the landing's edge) each way.
        let (up, down) = (o.first_flight_s.unwrap(), o.second_flight_s.unwrap());
        assert!(up > 1.0 && up < 30.0, "seed {seed}: ascent {up:.1} s");
        assert!(
            down > 1.0 && down < 30.0,
            "seed {seed}: descent {down:.1} s"
        );
        // It got over the landing, 8 x 0.18 = 1.44 m up, and back to the ground.
        let top = result
            .rows
            .iter()
            .map(|r| r.base_m[2])
            .fold(f32::MIN, f32::max);
        assert!(top > 1.44 + 0.4, "seed {seed}: highest base {top:.2} m");
        let last = result.rows.last().unwrap();
        assert!(last.base_m[2] < 0.7, "seed {seed}: ends on the exit");
    }
}

#[test]
fn a_sunken_landing_is_walked_down_first() {
    let (model, policy) = setup();
    let result = run(
        ScenarioKind::Staircase,
        &model,
        &policy,
        &expert_on(-0.12, 0.30, 3),
    );
    let o = result.summary.staircase.unwrap();
    assert_eq!(o.end, StaircaseEnd::Exit, "{o:?}");
    let lowest = result
        .rows
        .iter()
        .map(|r| r.base_m[2])
        .fold(f32::MAX, f32::min);
    assert!(lowest < 0.55 - 0.96 + 0.1, "lowest base {lowest:.2} m");
    assert_eq!(FlightPhase::FirstFlight.name(false), "descent");
}

#[test]
fn the_batch_does_not_depend_on_the_thread_count() {
    let (model, policy) = setup();
    let options = RunOptions {
        staircase: StaircaseOptions {
            tread_m: 0.30,
            ..StaircaseOptions::default()
        },
        ..RunOptions::default()
    };
    let batch = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                run_staircase_batch(&model, &policy, &options, &[0.10, 0.14], 1..=2, &|| {})
            })
    };
    let (one, two) = (batch(1), batch(2));
    assert_eq!(one.to_csv(), two.to_csv());
    let rows = one.rows();
    assert_eq!(rows.len(), 2);
    assert!(rows.iter().all(|r| r.runs == 2));
    let table = one.to_markdown(0.30);
    assert!(table.contains("| 0.10 | 2 |"), "{table}");
    // Each riser has its line of what raised the stops, and a riser without a stopped run says so.
    for (riser, runs) in [(0.10f32, &one.runs[0]), (0.14, &one.runs[1])] {
        let prefix = format!("- {riser:.2} m: falls after a stop ");
        let line = table
            .lines()
            .find(|l| l.starts_with(&prefix))
            .unwrap_or_else(|| panic!("no line for {riser} m: {table}"));
        let stopped = runs
            .iter()
            .filter(|s| s.staircase.is_some_and(|o| o.end == StaircaseEnd::Stopped))
            .count();
        assert_eq!(line.ends_with("; stops none"), stopped == 0, "{line}");
    }
    let header = one.to_csv().lines().next().unwrap().to_string();
    assert!(
        header.ends_with("safe_stop_ticks,stop_time_s,stop_reason"),
        "{header}"
    );
}
