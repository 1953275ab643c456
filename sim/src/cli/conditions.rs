//! Option groups that several jobs share: the policy file, and the conditions of a closed-loop run
//! (sensor noise, passenger, physics).

use std::path::PathBuf;

use sim::scenario::{Driver, RunOptions};
use sim::staircase::StaircaseOptions;
use sim_core::SimError;
use sim_core::passenger::PassengerConfig;
use sim_core::policy_io::{PolicyData, default_policy_path};
use sim_core::sensors::SensorNoise;
use sim_core::world::PhysicsConfig;

/// The policy file a job drives with.
#[derive(clap::Args, Debug, Clone)]
pub struct PolicyArgs {
    /// Policy file (default: fixtures/policy/student.postcard, or the untrained student while none
    /// is shipped).
    #[arg(long)]
    pub policy: Option<PathBuf>,
}

/// A loaded policy file and where it came from.
pub struct LoadedPolicy {
    /// The file's contents.
    pub data: PolicyData,
    /// Its path.
    pub path: PathBuf,
    /// Whether it is the untrained student (no trained one shipped, none given).
    pub untrained: bool,
}

impl PolicyArgs {
    /// Reads the policy file.
    pub fn load(&self) -> Result<LoadedPolicy, SimError> {
        let (path, untrained) = match &self.policy {
            Some(p) => (p.clone(), false),
            None => default_policy_path(),
        };
        Ok(LoadedPolicy {
            data: PolicyData::load(&path)?,
            path,
            untrained,
        })
    }
}

/// The conditions of a closed-loop run.
#[derive(clap::Args, Debug, Clone, Copy)]
pub struct ConditionsArgs {
    /// Add the reference's sensor noise (off by default, as in evaluation).
    #[arg(long)]
    pub noise: bool,
    /// Nominal 50 kg passenger without disturbances.
    #[arg(long)]
    pub nominal_passenger: bool,
    /// Use the reference's 200 Hz physics (four 5 ms steps with 4 solver iterations) instead of the
    /// default's four 5 ms steps with one.
    #[arg(long)]
    pub reference_physics: bool,
    /// Keep running after a fall.
    #[arg(long)]
    pub keep_going: bool,
}

impl ConditionsArgs {
    /// The passenger they ask for.
    pub fn passenger(&self) -> PassengerConfig {
        if self.nominal_passenger {
            PassengerConfig::NOMINAL
        } else {
            PassengerConfig::REFERENCE
        }
    }

    /// A run's options under these conditions, seeded with `seed`, with the course driven the
    /// careful way, the default staircase and the controller driving.
    pub fn run_options(&self, seed: u64) -> RunOptions {
        RunOptions {
            seed,
            noise: if self.noise {
                SensorNoise::REFERENCE
            } else {
                SensorNoise::NONE
            },
            passenger: self.passenger(),
            physics: if self.reference_physics {
                PhysicsConfig::REFERENCE_200HZ
            } else {
                PhysicsConfig::default()
            },
            stop_on_fall: !self.keep_going,
            course: sim::course::CourseOptions::CAREFUL_WALKING,
            staircase: StaircaseOptions::default(),
            driver: Driver::Controller,
        }
    }
}
