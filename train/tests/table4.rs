//! `train table4` on two episodes with the shipped policies: a walking and a wheeled row, each
//! teacher and the student evaluated on the same environments, the paper's figures beside them.

use sim_core::policy_io::fixture_policy;
use sim_core::robot::{RobotModel, default_urdf_path};
use train::table4::{LoadedPolicy, PAPER_TABLE4, markdown, table4};

#[test]
fn table4_evaluates_each_teacher_and_the_student_on_the_same_episodes() {
    let model = RobotModel::from_urdf_file(&default_urdf_path()).unwrap();
    let [walking, wheeled, student] = ["walking.postcard", "wheeled.postcard", "student.postcard"]
        .map(|name| LoadedPolicy::load(&fixture_policy(name)).unwrap());
    let rows = table4(&model, &walking, &wheeled, &student, 2, 5);
    assert_eq!(rows.len(), 2);
    for (row, (mode, individual, distilled)) in rows.iter().zip(PAPER_TABLE4) {
        assert_eq!(row.mode, format!("{mode:?}"));
        assert_eq!(
            (row.paper_individual, row.paper_distilled),
            (individual, distilled)
        );
        assert_eq!(row.individual.mode, row.mode);
        assert_eq!(row.distilled.mode, row.mode);
        assert_eq!(row.distilled.kind, "Student");
        assert_ne!(row.individual.kind, "Student");
        // The same environments: the same levels and sub-terrains, episode for episode.
        assert_eq!(row.individual.episodes, 2);
        assert_eq!(row.distilled.episodes, 2);
        let terrains = |r: &train::eval::EvalReport| {
            r.falls_by_terrain
                .iter()
                .map(|(t, [_, n])| (t.clone(), *n))
                .collect::<Vec<_>>()
        };
        assert_eq!(terrains(&row.individual), terrains(&row.distilled));
        assert!(row.individual.mean_return.is_finite() && row.distilled.mean_return.is_finite());
    }
    assert_eq!(markdown(&rows).lines().count(), 2 + 2);
}
