//! Shared helpers for the cross-crate tests in `tests/tests/`: fixture loading, untrained policies,
//! and proptest strategies for frames and commands.

#[path = "../../controller/support/untrained.rs"]
pub mod untrained;

pub mod strategies;

use std::path::PathBuf;

use controller::frame::ActuatorFrame;
use controller::layout::{JOINTS, NUM_POSITION_JOINTS};
use controller::policy::{PolicyError, PolicyFile};

/// Path of a file under the repository's `fixtures/` folder.
pub fn fixture_path(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../fixtures")
        .join(rel)
}

/// A policy file's bytes and its parameters, decoded into RAM.
pub struct LoadedPolicy {
    /// The file's bytes.
    pub bytes: Vec<u8>,
    /// Its parameters as f32.
    pub params: Vec<f32>,
}

impl LoadedPolicy {
    /// Parses `bytes` and copies its parameters out.
    pub fn from_bytes(bytes: Vec<u8>) -> Result<Self, PolicyError> {
        let file = PolicyFile::parse(&bytes)?;
        let mut params = vec![0.0; file.param_count()];
        file.read_params(&mut params)?;
        Ok(Self { bytes, params })
    }

    /// The untrained student of `fixtures/policy/` (random weights in the student's shape): what
    /// the controller's tests run, so that they do not change when a trained policy is shipped.
    pub fn untrained_student() -> Self {
        Self::fixture("policy/untrained_student.postcard")
    }

    /// Reads and parses a fixture policy, e.g. `"policy/untrained_student.postcard"`.
    pub fn fixture(rel: &str) -> Self {
        let bytes = std::fs::read(fixture_path(rel)).expect("fixture readable");
        Self::from_bytes(bytes).expect("fixture policy valid")
    }

    /// A ready controller over this policy.
    pub fn controller(&self) -> controller::Controller<'_> {
        controller::Controller::new(self.policy())
    }

    /// The policy, borrowing the parameters.
    pub fn policy(&self) -> controller::policy::Policy<'_> {
        let file = PolicyFile::parse(&self.bytes).expect("valid");
        controller::policy::Policy::new(&file, &self.params).expect("params match")
    }
}

/// Asserts what every controller output must be, whatever the input: each position target finite
/// and inside its joint's soft limits, each wheel target finite and inside its velocity limit, every
/// gain finite and non-negative, and the status word's stance margin finite.
pub fn assert_output_within_limits(out: &ActuatorFrame) {
    for (i, t) in out.position_target_rad.iter().enumerate() {
        let (lo, hi) = JOINTS[i].soft_limits_rad();
        assert!(
            t.is_finite() && (lo..=hi).contains(t),
            "joint {i} target {t} outside [{lo}, {hi}]"
        );
    }
    for (w, v) in out.wheel_velocity_target_rad_s.iter().enumerate() {
        let lim = JOINTS[NUM_POSITION_JOINTS + w].velocity_limit_rad_s;
        assert!(v.is_finite() && v.abs() <= lim, "wheel {w} target {v}");
    }
    assert!(
        out.kp_nm_rad
            .iter()
            .chain(&out.kd_nm_s_rad)
            .all(|g| g.is_finite() && *g >= 0.0)
    );
    assert!(out.status.stance_margin_m.is_finite());
}
