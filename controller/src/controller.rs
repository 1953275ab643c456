//! [`Controller::step`]: the one entry point, one call per 20 ms tick.

use crate::failsafe::checks::{self, Persistence};
use crate::failsafe::{Action, Condition, Decision, Failsafe, FaultFlags};
use crate::frame::{
    ActuatorFrame, Command, FrameLimits, SensorFrame, Status, StepFault, VelocityLimits,
};
use crate::layout::{
    ActionKind, JOINTS, JointKind, LocomotionMode, MAX_ACTION_DIM, NUM_JOINTS, NUM_POSITION_JOINTS,
};
use crate::mode::{self, ModeManager, ModeState, Plan, STILL_SPEED_M_S};
use crate::pipeline::Pipeline;
use crate::policy::Policy;
use crate::ramp::CommandRamp;
use crate::stance::{self, NO_SUPPORT_MARGIN_M, SupportSet};
use crate::time::{Duration, Instant};

/// Leg-joint damping in [`Action::Damp`], N m s/rad: four times the walking gain (5), so a fallen
/// robot's legs give way slowly instead of snapping, with no stiffness to fight the ground.
pub const DAMP_KD_NM_S_RAD: f32 = 20.0;
/// Leg-joint damping while the controller itself drives the joints (a transformation's trajectory,
/// a safe stop's posture hold), N m s/rad: four times the policies' 5, which lets the loaded robot
/// sway for seconds on its stiff legs; with no policy to balance it, the joints damp the sway.
pub const POSTURE_KD_NM_S_RAD: f32 = 20.0;
/// Wheel damping during a transformation, N m s/rad: a fortieth of the rolling servo's 40, enough to
/// stop a free wheel spinning, too little to brake the robot, so the wheels that land while the legs
/// carry the body backwards roll instead of skidding.
pub const TRANSFORM_WHEEL_KD_NM_S_RAD: f32 = 1.0;
/// Longest a safe stop lets the policy brake the robot (zero velocity command) before it holds the
/// posture; a robot at 1 m/s stops in well under a second.
pub const SAFE_STOP_BRAKE_TIME: Duration = Duration::from_millis(1500);

/// How a safe stop is being carried out.
#[derive(Clone, Copy, Debug, PartialEq)]
enum StopPhase {
    /// Not stopping.
    Off,
    /// The policy brakes to zero velocity (it and its inputs are healthy).
    Braking { since: Instant },
    /// The posture is held, wheels braked: the mode's posture, or the frozen targets of an aborted
    /// transformation.
    Holding { targets: [f32; NUM_JOINTS] },
}

/// The whole on-robot control state: the policy (borrowed parameters), the [`Pipeline`] around it,
/// the [`ModeManager`], the [`Failsafe`] and its checks.
///
/// Fixed size (`controller_size_is_fixed_and_small` in `tests/` measures it on a 64-bit host,
/// excluding the parameters it borrows); `step` additionally uses about 6 KiB of stack for the
/// observation and the student's hidden activations.
#[derive(Clone, Debug)]
pub struct Controller<'w> {
    policy: Option<Policy<'w>>,
    pipeline: Pipeline,
    modes: ModeManager,
    failsafe: Failsafe,
    tracking: Persistence,
    saturation: Persistence,
    stop: StopPhase,
    transform_aborted: bool,
    margin_m: f32,
    now: Instant,
    ramp: CommandRamp,
}

impl<'w> Controller<'w> {
    /// A controller running `policy` with the default frame and velocity limits. A teacher stays in
    /// its own mode; the student starts wheeled (REFERENCE 2.5) and can transform.
    pub fn new(policy: Policy<'w>) -> Self {
        let kind = policy.kind();
        let (mode, can_switch) = match kind {
            ActionKind::Walking => (LocomotionMode::Walking, false),
            ActionKind::Wheeled => (LocomotionMode::Wheeled, false),
            ActionKind::Student => (LocomotionMode::Wheeled, true),
        };
        Self::build(Some(policy), kind, mode, can_switch)
    }

    /// A controller without a usable policy (the weights failed to load): it reports
    /// [`Condition::InvalidPolicy`] and holds the posture of `mode` with braked wheels, forever.
    pub fn without_policy(mode: LocomotionMode) -> Self {
        Self::build(None, ActionKind::Student, mode, false)
    }

    fn build(
        policy: Option<Policy<'w>>,
        kind: ActionKind,
        mode: LocomotionMode,
        can_switch: bool,
    ) -> Self {
        Self {
            policy,
            pipeline: Pipeline::new(kind),
            modes: ModeManager::new(mode, can_switch),
            failsafe: Failsafe::new(),
            tracking: Persistence::new(checks::TRACKING_ERROR_TIME),
            saturation: Persistence::new(checks::SATURATION_TIME),
            stop: StopPhase::Off,
            transform_aborted: false,
            margin_m: 0.0,
            now: Instant::ZERO,
            ramp: CommandRamp::new(),
        }
    }

    /// Starts the student in `mode` instead of wheeled, for a robot that is already in that mode's
    /// posture. A teacher keeps its own mode.
    #[must_use]
    pub fn with_initial_mode(mut self, mode: LocomotionMode) -> Self {
        if self.pipeline.kind() == ActionKind::Student && self.policy.is_some() {
            self.modes = ModeManager::new(mode, true);
        }
        self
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

    /// The policy being run, if one is loaded.
    pub fn policy(&self) -> Option<&Policy<'w>> {
        self.policy.as_ref()
    }

    /// The pre- and post-processing state.
    pub fn pipeline(&self) -> &Pipeline {
        &self.pipeline
    }

    /// The mode manager.
    pub fn modes(&self) -> &ModeManager {
        &self.modes
    }

    /// The fail-safe engine.
    pub fn failsafe(&self) -> &Failsafe {
        &self.failsafe
    }

    /// The policy's previous raw (clipped) action.
    pub fn last_action(&self) -> &[f32; MAX_ACTION_DIM] {
        self.pipeline.last_action()
    }

    /// One control tick at `now` (the controller's own clock, never read here), with this tick's
    /// sensor frame (`None` when none arrived) and the operator's command. Deterministic,
    /// allocation-free and panic-free for every input.
    ///
    /// Phases: validate the frame and the command; run the checks (attitude, stance, tracking);
    /// let the mode manager plan (policy, transformation trajectory, abort); run the policy if the
    /// plan wants it (zero velocity while a request is pending or a stop brakes) and check its
    /// output; let the fail-safe decide; carry the decision out:
    ///
    /// | action | output |
    /// |---|---|
    /// | None, Warn | the plan: policy action or trajectory targets |
    /// | Hold | previous position targets, wheels ramped to zero; a transformation is aborted |
    /// | SafeStop | the policy brakes at zero velocity while it and its inputs are healthy, then the posture is held with braked wheels |
    /// | Damp | no stiffness, damping [`DAMP_KD_NM_S_RAD`] on the legs, braked wheels |
    ///
    /// `command.reset` restarts the pipeline (previous action, rate limiter, frame stamp) as at
    /// start-up and releases a latched stop when no condition of this tick asks for Hold or worse.
    pub fn step(
        &mut self,
        now: Instant,
        frame: Option<&SensorFrame>,
        command: &Command,
    ) -> ActuatorFrame {
        self.now = now;
        // A reset restarts the pipeline first, so this tick's frame is judged as a first frame; it
        // releases a latched stop only if this tick's conditions allow (step 4). Ignored while a
        // transformation runs: the policy cannot take over from a pose between the postures.
        if command.reset && !self.modes.is_transforming() {
            self.restart();
        }
        let mut flags = FaultFlags {
            invalid_policy: self.policy.is_none(),
            transform_aborted: self.transform_aborted,
            ..FaultFlags::default()
        };
        let mut fault = None;

        // 1. Inputs.
        let valid_command = match self.pipeline.validate_command(command) {
            Ok(c) => Some(c),
            Err(e) => {
                flags.command_rejected = true;
                fault = Some(StepFault::Command(e));
                None
            }
        };
        let valid_frame = match frame {
            None => {
                flags.frame_missing = true;
                None
            }
            Some(f) => match self.pipeline.validate(f) {
                Ok(v) => Some(v),
                Err(e) => {
                    flags.frame_rejected = true;
                    fault = Some(StepFault::Frame(e));
                    None
                }
            },
        };

        // 2. Checks of the frame.
        let latched = self.failsafe.latched().map(|d| d.action);
        let mut tick_stance = valid_frame
            .as_ref()
            .map(|v| stance::TickStance::new(v.frame()));
        if let Some(tick_stance) = tick_stance.as_mut() {
            let f = tick_stance.frame();
            checks::check_attitude(f, &mut flags);
            let set = if self.modes.is_transforming() {
                SupportSet::Any
            } else {
                mode::support_set(self.modes.mode())
            };
            self.margin_m = tick_stance.margin_m(set);
            let at_rest = valid_command.is_some_and(|c| c.velocity() == [0.0; 3])
                && f.planar_speed_m_s() < STILL_SPEED_M_S;
            let stance_expected = self.modes.mode() == LocomotionMode::Wheeled || at_rest;
            if !self.modes.is_transforming() && stance_expected && self.margin_m < 0.0 {
                flags.raise(Condition::StanceMargin);
            }
            let tracked = !self.modes.is_transforming() && latched != Some(Action::Damp);
            let lagging = tracked
                && self.pipeline.last_targets().is_some_and(|t| {
                    checks::tracking_error_present(f, t, checks::TRACKING_ERROR_LIMIT_RAD)
                });
            if self.tracking.update(now, lagging) {
                flags.raise(Condition::TrackingError);
            }
        }

        // 3. The mode manager's plan, and the policy if the plan wants it.
        let stopping = latched.is_some();
        let mut plan = None;
        let mut policy_targets = None;
        if let (Some(valid), Some(tick_stance), Some(cmd)) =
            (&valid_frame, tick_stance.as_mut(), valid_command)
        {
            let last = self
                .pipeline
                .last_targets()
                .copied()
                .unwrap_or_else(|| mode::posture(self.modes.mode()));
            let p = if stopping {
                Plan::Policy {
                    mode: self.modes.mode(),
                    hold_still: true,
                }
            } else {
                self.modes
                    .plan(now, tick_stance, cmd.requested_mode(), &last)
            };
            if p == Plan::Aborted {
                self.transform_aborted = true;
                flags.raise(Condition::TransformAborted);
            }
            if let (Plan::Policy { mode, hold_still }, Some(policy)) = (p, &self.policy) {
                let target = if hold_still { [0.0; 3] } else { cmd.velocity() };
                let cmd = cmd.with_velocity(self.ramp.step(target));
                let obs = self.pipeline.observation(valid, &cmd, mode);
                let mut raw = [0.0; MAX_ACTION_DIM];
                let ran = policy.infer(obs.as_slice(), &mut raw);
                if !ran || raw.iter().any(|a| !a.is_finite()) {
                    flags.raise(Condition::PolicyNonFinite);
                    fault = Some(StepFault::PolicyOutput);
                } else {
                    let saturated = checks::saturation_present(&raw, policy.kind().action_dim());
                    if self.saturation.update(now, saturated) {
                        flags.raise(Condition::PolicySaturated);
                    }
                    policy_targets = Some(raw);
                }
            }
            plan = Some(p);
        }

        // 4. The fail-safe's decision.
        let decision = self.failsafe.update(now, &flags, command.reset);

        // 5. Carry it out.
        let mut out = match decision.action {
            Action::Damp => {
                self.modes.cancel();
                self.damp()
            }
            Action::SafeStop => {
                self.safe_stop(&decision, valid_frame.map(|v| *v.frame()), policy_targets)
            }
            Action::Hold => {
                if self.modes.is_transforming() {
                    self.modes.cancel();
                    self.transform_aborted = true;
                }
                self.pipeline.hold(fault.unwrap_or(StepFault::PolicyOutput))
            }
            Action::None | Action::Warn => match (plan, policy_targets) {
                (
                    Some(Plan::Trajectory {
                        targets, moving, ..
                    }),
                    _,
                ) => {
                    // A transformation starts and ends at rest: the command ramps up from zero after.
                    self.ramp.reset();
                    let out = with_posture_damping(self.pipeline.drive(targets));
                    if moving {
                        with_rolling_wheels(out)
                    } else {
                        out
                    }
                }
                (Some(Plan::Finished { mode }), _) => {
                    self.pipeline.enter_mode(mode);
                    with_posture_damping(self.pipeline.drive(mode::posture(mode)))
                }
                (Some(Plan::Policy { .. }), Some(raw)) => self.pipeline.act(&raw),
                // Unreachable by construction (no plan means a missing input, which holds); hold.
                _ => self.pipeline.hold(fault.unwrap_or(StepFault::PolicyOutput)),
            },
        };
        if decision.action < Action::SafeStop {
            self.stop = StopPhase::Off;
        }
        out.status = Status {
            mode: self.modes.mode(),
            state: if decision.action >= Action::SafeStop {
                ModeState::SafeStop
            } else if self.modes.is_transforming() {
                ModeState::Transforming
            } else {
                ModeState::of(self.modes.mode())
            },
            action: decision.action,
            reason: decision.reason,
            stance_margin_m: if self.margin_m.is_finite() {
                self.margin_m
            } else {
                NO_SUPPORT_MARGIN_M
            },
            fault,
        };
        out
    }

    /// On a reset request: start the pipeline and the checks' timers over, as at start-up, in the
    /// current mode. A stop being carried out continues until the fail-safe releases it.
    fn restart(&mut self) {
        self.pipeline.reset();
        self.ramp.reset();
        self.modes.cancel();
        self.tracking.clear();
        self.saturation.clear();
        self.transform_aborted = false;
    }

    fn safe_stop(
        &mut self,
        decision: &Decision,
        frame: Option<SensorFrame>,
        policy_targets: Option<[f32; MAX_ACTION_DIM]>,
    ) -> ActuatorFrame {
        let was_transforming = self.modes.is_transforming() || self.transform_aborted;
        self.modes.cancel();
        let last = self
            .pipeline
            .last_targets()
            .copied()
            .unwrap_or_else(|| mode::posture(self.modes.mode()));
        let policy_trusted = !matches!(
            decision.reason,
            Some(
                Condition::PolicyNonFinite
                    | Condition::PolicySaturated
                    | Condition::InvalidPolicy
                    | Condition::TransformAborted
            )
        ) && !was_transforming;
        if self.stop == StopPhase::Off {
            self.stop = if policy_trusted {
                StopPhase::Braking { since: self.now }
            } else {
                StopPhase::Holding {
                    targets: if was_transforming {
                        last
                    } else {
                        mode::posture(self.modes.mode())
                    },
                }
            };
        }
        if let StopPhase::Braking { since } = self.stop {
            let braked_long = self
                .now
                .checked_since(since)
                .is_some_and(|d| d.total_micros() >= SAFE_STOP_BRAKE_TIME.total_micros());
            let still = frame.is_some_and(|f| f.planar_speed_m_s() < STILL_SPEED_M_S);
            match policy_targets {
                Some(raw) if policy_trusted && !braked_long && !still => {
                    return self.pipeline.act(&raw);
                }
                _ => {
                    self.stop = StopPhase::Holding {
                        targets: mode::posture(self.modes.mode()),
                    }
                }
            }
        }
        let targets = match self.stop {
            StopPhase::Holding { targets } => targets,
            _ => last,
        };
        // Position targets towards the posture at the rate limit, wheel targets braked to zero.
        let mut t = targets;
        t[NUM_POSITION_JOINTS..].fill(0.0);
        with_posture_damping(self.pipeline.drive(t))
    }

    fn damp(&mut self) -> ActuatorFrame {
        let mut out = self.pipeline.hold(StepFault::PolicyOutput);
        for (i, j) in JOINTS.iter().enumerate() {
            if j.is_position() {
                out.kp_nm_rad[i] = 0.0;
                out.kd_nm_s_rad[i] = DAMP_KD_NM_S_RAD;
            }
        }
        out.wheel_velocity_target_rad_s = [0.0; 4];
        out
    }
}

/// Raises the leg joints' damping to [`POSTURE_KD_NM_S_RAD`] (steering and wheels unchanged).
fn with_posture_damping(mut out: ActuatorFrame) -> ActuatorFrame {
    for (i, j) in JOINTS.iter().enumerate() {
        if j.is_position() && j.kind != JointKind::Upper2 {
            out.kd_nm_s_rad[i] = out.kd_nm_s_rad[i].max(POSTURE_KD_NM_S_RAD);
        }
    }
    out
}

/// Lowers the wheels' damping to [`TRANSFORM_WHEEL_KD_NM_S_RAD`], so they roll with the body as the
/// legs move it over the ground instead of skidding.
fn with_rolling_wheels(mut out: ActuatorFrame) -> ActuatorFrame {
    for (i, j) in JOINTS.iter().enumerate() {
        if !j.is_position() {
            out.kd_nm_s_rad[i] = TRANSFORM_WHEEL_KD_NM_S_RAD;
        }
    }
    out
}
