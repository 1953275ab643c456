//! `sim bench`: physics steps/s and policy steps/s.

use sim_core::SimError;
use sim_core::policy_io::{PolicyData, fixture_policy};
use sim_core::robot::RobotModel;

/// Prints the figures (with the untrained student: its inference costs what the shipped one's does).
pub fn run(model: &RobotModel) -> Result<(), SimError> {
    let policy = PolicyData::load(&fixture_policy("untrained_student.postcard"))?;
    sim::bench::print_bench(model, &policy);
    Ok(())
}
