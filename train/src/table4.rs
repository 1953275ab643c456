//! The paper's Table 4 in one command (`cargo run --release -p train -- table4`): each mode's
//! teacher (the paper's "individual policy") and the student in that mode ("distilled"), evaluated
//! by [`crate::eval::evaluate`] on the same seeds, reward sums beside tracking and falls, and the
//! paper's own figures for reference.

use std::fmt::Write as _;

use controller::layout::LocomotionMode;
use sim_core::robot::RobotModel;

use crate::eval::{Diagnosis, EvalReport, evaluate};

/// The paper's Table 4 (section 6.2, deterministic actions): episode reward sums of the individual
/// policies and of the distilled student, `(mode, individual, distilled)`.
pub const PAPER_TABLE4: [(LocomotionMode, f32, f32); 2] = [
    (LocomotionMode::Walking, 17.51, 16.87),
    (LocomotionMode::Wheeled, 13.75, 11.01),
];

/// A policy file's bytes and its parameters.
pub struct LoadedPolicy {
    /// The file.
    pub bytes: Vec<u8>,
    /// Its parameters.
    pub params: Vec<f32>,
}

impl LoadedPolicy {
    /// Reads and checks the policy file at `path`.
    pub fn load(path: &std::path::Path) -> Result<Self, crate::TrainError> {
        use crate::TrainError;
        let bytes = std::fs::read(path).map_err(TrainError::io(path))?;
        let file =
            controller::policy::PolicyFile::parse(&bytes).map_err(TrainError::policy(path))?;
        let mut params = vec![0.0; file.param_count()];
        file.read_params(&mut params)
            .map_err(TrainError::policy(path))?;
        Ok(Self { bytes, params })
    }
}

/// One mode's row: the teacher's and the student's evaluations, on the same environments.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Table4Row {
    /// The mode.
    pub mode: String,
    /// The mode's teacher.
    pub individual: EvalReport,
    /// The student in the mode.
    pub distilled: EvalReport,
    /// The paper's individual reward sum.
    pub paper_individual: f32,
    /// The paper's distilled reward sum.
    pub paper_distilled: f32,
}

/// Evaluates the walking teacher and the student walking, then the wheeled teacher and the student
/// rolling, each on `episodes` environments seeded from `seed` (all ten levels, noise, passenger
/// randomisation and disturbances on).
pub fn table4(
    model: &RobotModel,
    walking: &LoadedPolicy,
    wheeled: &LoadedPolicy,
    student: &LoadedPolicy,
    episodes: usize,
    seed: u64,
) -> Vec<Table4Row> {
    let diagnosis = Diagnosis::default();
    PAPER_TABLE4
        .iter()
        .map(|&(mode, paper_individual, paper_distilled)| {
            let teacher = match mode {
                LocomotionMode::Walking => walking,
                LocomotionMode::Wheeled => wheeled,
            };
            let run = |p: &LoadedPolicy| {
                evaluate(
                    model.clone(),
                    &p.bytes,
                    &p.params,
                    mode,
                    episodes,
                    seed,
                    &diagnosis,
                )
            };
            Table4Row {
                mode: format!("{mode:?}"),
                individual: run(teacher),
                distilled: run(student),
                paper_individual,
                paper_distilled,
            }
        })
        .collect()
}

/// The table as Markdown: the paper's columns (reward sums), then tracking and falls, then the
/// paper's figures.
pub fn markdown(rows: &[Table4Row]) -> String {
    let mut s = String::from(
        "| mode | individual reward | distilled reward | individual tracking m/s | distilled tracking m/s | individual falls | distilled falls | paper individual | paper distilled |\n|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        let _ = writeln!(
            s,
            "| {} | {:.2} | {:.2} | {:.3} | {:.3} | {:.1} % | {:.1} % | {:.2} | {:.2} |",
            r.mode,
            r.individual.mean_return,
            r.distilled.mean_return,
            r.individual.tracking_rms_m_s,
            r.distilled.tracking_rms_m_s,
            100.0 * r.individual.fall_fraction,
            100.0 * r.distilled.fall_fraction,
            r.paper_individual,
            r.paper_distilled,
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_paper_rows_are_walking_then_wheeled() {
        assert_eq!(PAPER_TABLE4[0].0, LocomotionMode::Walking);
        assert_eq!(PAPER_TABLE4[1].0, LocomotionMode::Wheeled);
        // The paper's distilled policy scores below its individual ones in both modes.
        assert!(PAPER_TABLE4.iter().all(|(_, i, d)| d < i));
    }
}
