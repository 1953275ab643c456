//! The course's batch mode (`sim -- --scenario course --seeds A..B`) on two seeds with the shipped
//! student: one summary per seed in seed order, each the same as the seed's single run, with an end
//! that agrees with its figures (a goal is a crossing of the goal line without a fall, at a
//! recorded time; a fall has its place), and the table and CSV that report them.

use sim::course::batch::{CourseRun, parse_seeds, run_course_batch};
use sim::course::{COURSE_TIME_LIMIT_S, CourseEnd};
use sim::scenario::{RunOptions, ScenarioKind, run};
use sim_core::policy_io::{PolicyData, fixture_policy};
use sim_core::robot::{RobotModel, default_urdf_path};
use sim_core::terrain::{COURSE_GOAL_Y_M, COURSE_START_Y_M};

#[test]
fn a_batch_of_two_seeds_reports_each_run_as_its_single_run_does() {
    let model = RobotModel::from_urdf_file(&default_urdf_path()).unwrap();
    let policy = PolicyData::load(&fixture_policy("student.postcard")).unwrap();
    let options = RunOptions::default();
    // Seed 7 reached the goal with the student shipped on 2026-12-17, seed 1 did not; the test
    // holds for any outcome.
    let batch = run_course_batch(&model, &policy, &options, 6..=7, &|| {});
    assert_eq!(
        batch.runs.iter().map(|s| s.seed).collect::<Vec<_>>(),
        [6, 7]
    );
    for s in &batch.runs {
        let single = run(
            ScenarioKind::Course,
            &model,
            &policy,
            &RunOptions {
                seed: s.seed,
                ..options
            },
        );
        // Debug text, because the per-area mode agreement is NaN for areas never reached.
        assert_eq!(
            format!("{s:?}"),
            format!("{:?}", CourseRun::of(&single.summary).unwrap()),
            "seed {}",
            s.seed
        );
        let end = s.course.end;
        let last_y = single.rows.last().unwrap().base_m[1];
        let progress = s.course.progress_m;
        assert!(
            (progress - (last_y - single.rows[0].base_m[1])).abs() < 0.05,
            "progress is along +y from the start"
        );
        assert!((single.rows[0].base_m[1] - COURSE_START_Y_M).abs() < 0.6);
        assert!(s.time_s <= COURSE_TIME_LIMIT_S + 0.021);
        match end {
            CourseEnd::Goal => {
                assert!(s.course.success());
                assert!(s.fall.is_none());
                let t = s.course.goal_time_s.expect("a goal has its time");
                assert!(
                    (t - s.time_s).abs() <= 0.021,
                    "the run ends at the crossing"
                );
                // The last row is the state before the crossing tick; the crossing is within a tick.
                assert!(last_y > COURSE_GOAL_Y_M - 0.1, "y {last_y}");
            }
            CourseEnd::Fell => {
                assert!(!s.course.success());
                let fall = s.fall.expect("a fall has its time, place, cause and mode");
                assert!(s.course.goal_time_s.is_none());
                assert!(fall.base_xy_m[1] < COURSE_GOAL_Y_M);
                assert!(fall.time_s <= s.time_s);
            }
            CourseEnd::Stopped | CourseEnd::TimeLimit => {
                if end == CourseEnd::Stopped {
                    let stop = s.first_stop.expect("a latched stop has its first tick");
                    assert!(stop.time_s + 4.9 <= s.time_s, "held 5 s before the end");
                }
                assert!(s.fall.is_none());
                assert!(!s.course.success());
                assert!(s.course.goal_time_s.is_none());
            }
        }
    }
    let table = batch.to_string();
    assert!(table.contains("goal without a fall"));
    let rows = table
        .lines()
        .filter(|l| l.starts_with("| 6 |") || l.starts_with("| 7 |"));
    assert_eq!(rows.count(), 2);
    let csv = batch.to_csv();
    assert_eq!(csv.lines().count(), 3);
    assert!(csv.lines().all(|l| l.split(',').count() == 14));
    let figures = batch.figures().to_string();
    assert!(
        figures.contains("worst runs") && figures.contains("seed 6") && figures.contains("seed 7")
    );
    assert_eq!(batch.worst_runs(1).len(), 1);
    for s in &batch.runs {
        let d = s.course.difficulty;
        assert!((0.0..1.0).contains(&d), "difficulty {d}");
    }
    let by_row = batch.goals_by_row();
    assert_eq!(by_row.iter().map(|r| r.1).sum::<usize>(), 2);
    assert_eq!(by_row.iter().map(|r| r.0).sum::<usize>(), batch.successes());
    assert_eq!(
        batch.successes(),
        batch.runs.iter().filter(|s| s.course.success()).count()
    );
    assert_eq!(parse_seeds("6..7"), Ok(6..=7));
}

#[test]
fn a_batch_gives_the_same_bytes_on_one_and_two_threads() {
    let model = RobotModel::from_urdf_file(&default_urdf_path()).unwrap();
    let policy = PolicyData::load(&fixture_policy("student.postcard")).unwrap();
    let options = RunOptions::default();
    let on = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| run_course_batch(&model, &policy, &options, 4..=5, &|| {}))
    };
    let (one, two) = (on(1), on(2));
    assert_eq!(one.to_csv(), two.to_csv());
    assert_eq!(one.to_string(), two.to_string());
    assert_eq!(
        serde_json::to_string(&one).unwrap(),
        serde_json::to_string(&two).unwrap()
    );
    assert_eq!(one.progress_by_second_m, two.progress_by_second_m);
}
