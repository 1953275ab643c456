//! `sim table5` on two runs per scenario with the shipped student: four rows in the paper's order
//! and the autonomous one, each with its two runs, a walking-only row without transformations, and
//! the same table whatever the thread count.

use sim::course::table5::{SCENARIOS, csv, markdown, run_table5};
use sim::scenario::RunOptions;
use sim_core::policy_io::{PolicyData, fixture_policy};
use sim_core::robot::{RobotModel, default_urdf_path};

#[test]
fn table5_has_five_rows_and_does_not_depend_on_the_thread_count() {
    let model = RobotModel::from_urdf_file(&default_urdf_path()).unwrap();
    let policy = PolicyData::load(&fixture_policy("student.postcard")).unwrap();
    let options = RunOptions::default();
    let results = run_table5(&model, &policy, &options, 3..=4, &|| {});
    assert_eq!(results.len(), 5);
    for (r, s) in results.iter().zip(SCENARIOS) {
        assert_eq!(r.scenario, s);
        assert_eq!(
            r.batch.runs.iter().map(|s| s.seed).collect::<Vec<_>>(),
            [3, 4]
        );
        assert_eq!(r.batch.progress_by_second_m.len(), 2);
    }
    assert!(SCENARIOS[0].course.walking_only);
    assert_eq!(results[0].mean_transformations(), 0.0, "walking only");
    let table = markdown(&results);
    assert_eq!(table.lines().count(), 2 + 5, "{table}");
    assert_eq!(csv(&results).lines().count(), 1 + 5);
    let one_thread = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap()
        .install(|| run_table5(&model, &policy, &options, 3..=4, &|| {}));
    assert_eq!(csv(&one_thread), csv(&results));
    assert_eq!(markdown(&one_thread), table);
}
