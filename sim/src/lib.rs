//! The tqw lab around the simulator (`sim-core`) and its experts (`experts`): scenarios, the long
//! course and its batch, the staircase batch, Table 5, sway, the fault campaign, golden traces, run
//! reports, Rerun recordings (feature `record`) and the benchmark, each driven by one subcommand of
//! the `sim` binary.

pub mod bench;
pub mod comfort;
pub mod course;
pub mod faults;
pub mod golden;
pub mod html;
pub mod record;
pub mod report;
pub mod scenario;
pub mod staircase;
pub mod sway;
pub mod table;
