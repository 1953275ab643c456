//! [`Controller::step`]: the one entry point, one call per 20 ms tick.

use crate::frame::{ActuatorFrame, Command, FrameLimits, SensorFrame, StepFault, VelocityLimits};
use crate::layout::MAX_ACTION_DIM;
use crate::pipeline::Pipeline;
use crate::policy::Policy;

/// The whole on-robot control state: the policy (borrowed parameters) and the [`Pipeline`] around it.
///
/// Fixed size (`controller_size_is_fixed_and_small` in `tests/` measures it on a 64-bit host,
/// excluding the parameters it borrows); `step` additionally uses about 6 KiB of stack for the
/// observation and the student's hidden activations.
#[derive(Clone, Debug)]
pub struct Controller<'w> {
    policy: Policy<'w>,
    pipeline: Pipeline,
}

impl<'w> Controller<'w> {
    /// A controller running `policy` with the default frame and velocity limits.
    pub fn new(policy: Policy<'w>) -> Self {
        Self {
            pipeline: Pipeline::new(policy.kind()),
            policy,
        }
    }

    /// Replaces the sensor range limits.
    #[must_use]
    pub fn with_frame_limits(mut self, limits: FrameLimits) -> Self {
        self.pipeline = self.pipeline.with_frame_limits(limits);
        self
    }

    /// Replaces the velocity command envelope.
    #[must_use]
    pub fn with_velocity_limits(mut self, limits: VelocityLimits) -> Self {
        self.pipeline = self.pipeline.with_velocity_limits(limits);
        self
    }

    /// The policy being run.
    pub fn policy(&self) -> &Policy<'w> {
        &self.policy
    }

    /// The pre- and post-processing state.
    pub fn pipeline(&self) -> &Pipeline {
        &self.pipeline
    }

    /// The policy's previous raw (clipped) action.
    pub fn last_action(&self) -> &[f32; MAX_ACTION_DIM] {
        self.pipeline.last_action()
    }

    /// Forgets everything kept between ticks, as at start-up.
    pub fn reset(&mut self) {
        self.pipeline.reset();
    }

    /// One control tick. Deterministic, allocation-free and panic-free for every input.
    ///
    /// Phases ([`Pipeline`]): validate the frame and the command; choose the mode (the command's
    /// request for the student; the mode manager of ARCHITECTURE.md section 5 will take over this
    /// phase); build the observation; run the policy; map, clip and rate-limit the action. A rejected
    /// frame or command or a non-finite policy output skips the policy and *holds*: the previous
    /// position targets are kept and the wheels are ramped towards zero at the wheel acceleration
    /// limit; the fault is in the status word. (Escalation beyond a hold is the fail-safe's job.)
    pub fn step(&mut self, frame: &SensorFrame, command: &Command) -> ActuatorFrame {
        match self.pipeline.observe(frame, command) {
            Ok(obs) => {
                let mut raw = [0.0; MAX_ACTION_DIM];
                if self.policy.infer(obs.as_slice(), &mut raw) {
                    self.pipeline.act(&raw)
                } else {
                    self.pipeline.hold(StepFault::PolicyOutput)
                }
            }
            Err(fault) => self.pipeline.hold(fault),
        }
    }
}
