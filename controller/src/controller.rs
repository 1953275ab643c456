//! [`Controller::step`]: the one entry point, one call per 20 ms tick.

use crate::failsafe::checks::{self, Persistence};
use crate::failsafe::drive::DriveCheck;
use crate::failsafe::stuck::StuckJointCheck;
use crate::failsafe::{Action, Condition, Decision, Failsafe, FaultFlags};
use crate::frame::{
    ActuatorFrame, Command, FrameLimits, SensorFrame, ValidCommand, ValidFrame, VelocityLimits,
};
use crate::layout::{
    ActionKind, JOINTS, JointKind, LocomotionMode, MAX_ACTION_DIM, NUM_POSITION_JOINTS,
};
use crate::mode::{self, ModeManager, ModeState, Plan, STILL_SPEED_M_S};
use crate::mode_select::{ModeAdvice, ModeSelector, SelectorInput};
use crate::pipeline::Pipeline;
use crate::policy::{Policy, PolicyError};
use crate::ramp::{self, CommandRamp};
use crate::reverse;
use crate::safe_stop::{self, StopPhase};
use crate::stance::{self, NO_SUPPORT_MARGIN_M, SupportSet};
use crate::status::{Status, StepFault};
use crate::time::{Duration, Instant};

/// Leg-joint damping in [`Action::Damp`], N m s/rad: four times the walking gain (5), so a fallen
/// robot's legs give way slowly instead of snapping, with no stiffness to fight the ground.
pub const DAMP_KD_NM_S_RAD: f32 = 20.0;
/// Leg-joint damping while the controller itself drives the joints (a transformation's trajectory,
/// a safe stop's posture hold), N m s/rad: four times the policies' 5, which lets the loaded robot
/// sway for seconds on its stiff legs; with no policy to balance it, the joints damp the sway.
pub const POSTURE_KD_NM_S_RAD: f32 = 20.0;
/// Wheel damping during a transformation's move, N m s/rad: a hundredth of the rolling servo's 100.
/// The wheels' targets are the rates at which they roll with the legs' motion ([`crate::rolling`]);
/// this gain lets them follow those rates without holding the body against the feet (a stiffer
/// wheel, 10 or 40, shook the seat more: `docs/design.md`, "Transformation").
pub const TRANSFORM_WHEEL_KD_NM_S_RAD: f32 = 1.0;
/// Longest a safe stop in wheeled mode lets the policy brake the robot (zero velocity command) before
/// it holds the posture on braked wheels; a robot at 1 m/s stops in well under a second. A walking
/// stop keeps its healthy policy balancing without a limit (the `safe_stop` module).
pub const SAFE_STOP_BRAKE_TIME: Duration = Duration::from_millis(1500);

/// This tick's checked inputs: each `None` when missing or rejected.
struct Inputs<'f> {
    command: Option<ValidCommand>,
    frame: Option<ValidFrame<'f>>,
}

/// What the tick has found so far: the conditions raised, and the input or output fault to report.
struct Findings {
    flags: FaultFlags,
    fault: Option<StepFault>,
}

/// The whole on-robot control state: the policy (borrowed parameters), the [`Pipeline`] around it,
/// the [`ModeManager`], the [`Failsafe`] and its checks.
///
/// Fixed size (a const assertion below bounds it on every target, excluding the parameters it
/// borrows); `step` additionally uses about 6 KiB of stack for the observation and the student's
/// hidden activations.
#[derive(Clone, Debug)]
pub struct Controller<'w> {
    policy: Option<Policy<'w>>,
    pipeline: Pipeline,
    modes: ModeManager,
    failsafe: Failsafe,
    tracking: Persistence,
    stuck: StuckJointCheck,
    drives: DriveCheck,
    stop: StopPhase,
    transform_aborted: bool,
    /// When the last transformation handed the robot to the new mode's policy, while its hand-over
    /// blend ([`mode::HANDOVER_TIME`]) runs.
    handover_since: Option<Instant>,
    margin_m: f32,
    now: Instant,
    ramp: CommandRamp,
    selector: ModeSelector,
    advice: Option<ModeAdvice>,
    scan_noise_m: f32,
    /// This tick's ramped forward speed while the controller reverses the wheeled robot instead
    /// of the policy ([`crate::reverse`]), m/s.
    reversing_m_s: Option<f32>,
}

// Everything kept between ticks, the parameters borrowed, not included: a pipeline, a mode manager
// (a transformation's start targets), a safe-stop posture, the stuck-joint check's window (0.35 KiB),
// the dead-drive check's last four targets (0.4 KiB), the command ramp's velocity and rate, the mode
// selector's counters and advice (40 B) and its filtered height scan (0.73 KiB): about 2.3 KiB.
const _: () = assert!(core::mem::size_of::<Controller<'static>>() <= 2400);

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
            stuck: StuckJointCheck::new(),
            drives: DriveCheck::new(),
            stop: StopPhase::Off,
            transform_aborted: false,
            handover_since: None,
            margin_m: 0.0,
            now: Instant::ZERO,
            ramp: CommandRamp::new(),
            selector: ModeSelector::new(mode),
            advice: None,
            scan_noise_m: 0.0,
            reversing_m_s: None,
        }
    }

    /// Starts the student in `mode` instead of wheeled, for a robot that is already in that mode's
    /// posture. A teacher keeps its own mode.
    #[must_use]
    pub fn with_initial_mode(mut self, mode: LocomotionMode) -> Self {
        if self.pipeline.kind() == ActionKind::Student && self.policy.is_some() {
            self.modes = ModeManager::new(mode, true);
            self.selector = ModeSelector::new(mode);
        }
        self
    }

    /// Tells the mode selector the half-width of the height scan's per-ray noise, m (0 by default:
    /// a filtered elevation map), whose variance it takes off the ground's roughness.
    #[must_use]
    pub fn with_scan_noise_m(mut self, noise_m: f32) -> Self {
        self.scan_noise_m = if noise_m.is_finite() {
            noise_m.max(0.0)
        } else {
            0.0
        };
        self
    }

    /// The mode selector's advice of the last tick (`None` before the first valid command or when
    /// the robot cannot switch modes).
    pub fn mode_advice(&self) -> Option<ModeAdvice> {
        self.advice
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

    /// Swaps in `policy` for the next tick and keeps everything else: the mode, the fail-safe (a
    /// latched stop stays latched), the previous action and the checks' timers. For weights
    /// updated at run time and for fault injection (a policy whose output saturates). The new
    /// policy must be of the running one's kind ([`PolicyError::ShapeMismatch`] otherwise, and
    /// nothing changes); a controller built without a policy takes none.
    pub fn replace_policy(&mut self, policy: Policy<'w>) -> Result<(), PolicyError> {
        match &self.policy {
            Some(running) if running.kind() == policy.kind() => {
                self.policy = Some(policy);
                Ok(())
            }
            _ => Err(PolicyError::ShapeMismatch),
        }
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
    /// Phases, in order: `read_inputs` (validate the command and the frame), `run_checks`
    /// (attitude, stance, tracking), `plan` (the mode manager: policy, transformation trajectory,
    /// abort), `infer` (the policy if the plan runs it, and its output's checks), the fail-safe's
    /// decision, and `actuate` (carry it out):
    ///
    /// | action | output |
    /// |---|---|
    /// | None, Warn | the plan: policy action or trajectory targets; a backwards command in wheeled mode is rolled by the controller ([`crate::reverse`]) |
    /// | Hold | previous position targets, wheels ramped to zero; a transformation pauses and resumes after the fault |
    /// | SafeStop | walking: a healthy policy balances at zero velocity for as long as it and its inputs stay healthy; wheeled: it brakes, then the posture is held on braked wheels; without a policy to trust, the posture is held |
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
        // releases a latched stop only if this tick's conditions allow (`decide`). Ignored while a
        // transformation runs: the policy cannot take over from a pose between the postures.
        if command.reset && !self.modes.is_transforming() {
            self.restart();
        }
        let mut found = Findings {
            flags: FaultFlags {
                invalid_policy: self.policy.is_none(),
                transform_aborted: self.transform_aborted,
                ..FaultFlags::default()
            },
            fault: None,
        };
        let mut inputs = self.read_inputs(frame, command, &mut found);
        inputs.command = inputs
            .command
            .map(|c| self.select_mode(c, inputs.frame.as_ref()));
        let latched = self.failsafe.latched().map(|d| d.action);
        let mut tick_stance = self.run_checks(&inputs, latched, &mut found);
        let plan = match tick_stance.as_mut() {
            Some(tick_stance) => self.plan(&inputs, tick_stance, latched, &mut found),
            None => None,
        };
        let policy_targets = self.infer(&inputs, plan, &mut found);
        let decision = self.failsafe.update(now, &found.flags, command.reset);
        let mut out = self.actuate(&decision, &inputs, plan, policy_targets, found.fault);
        out.status = self.status(&decision, found.fault);
        self.drives.remember(&out);
        out
    }

    /// Phase 1: validate the command and the frame; a rejected or missing one raises its condition.
    fn read_inputs<'f>(
        &mut self,
        frame: Option<&'f SensorFrame>,
        command: &Command,
        found: &mut Findings,
    ) -> Inputs<'f> {
        let command = match self.pipeline.validate_command(command) {
            Ok(c) => Some(c),
            Err(e) => {
                found.flags.command_rejected = true;
                found.fault = Some(StepFault::Command(e));
                None
            }
        };
        let frame = match frame {
            None => {
                found.flags.frame_missing = true;
                None
            }
            Some(f) => match self.pipeline.validate(f) {
                Ok(v) => Some(v),
                Err(e) => {
                    found.flags.frame_rejected = true;
                    found.fault = Some(StepFault::Frame(e));
                    None
                }
            },
        };
        Inputs { command, frame }
    }

    /// Phase 1b: the mode to act in. A pinned request is the operator's; for
    /// [`crate::frame::ModeRequest::Auto`] the mode selector chooses from the frame's height scan
    /// and may cap the planar speed or back the robot up (without a valid frame it keeps its last
    /// choice, stands, and the fail-safe deals with the frame). It backs up only while the operator
    /// asks for motion: a stop or a standing command stands. A controller that cannot transform (a
    /// teacher, no policy) acts in its own mode.
    fn select_mode(
        &mut self,
        command: ValidCommand,
        frame: Option<&ValidFrame<'_>>,
    ) -> ValidCommand {
        if !self.modes.can_switch() {
            self.advice = None;
            return command.with_mode(self.modes.mode());
        }
        // A refused request (the settle timed out) is withdrawn: the selector starts again from
        // the mode the robot is in, and asks again only when its rule does.
        if command.request().mode().is_none() && self.modes.refused() {
            self.selector.pin(self.modes.mode());
        }
        let motion_asked = command.velocity() != [0.0; 3];
        let advice = match (command.request().mode(), frame) {
            (Some(pinned), _) => self.selector.pin(pinned),
            (None, Some(valid)) => {
                let f = valid.frame();
                self.selector.update(&SelectorInput {
                    scan: &f.height_scan_m,
                    scan_noise_m: self.scan_noise_m,
                    mode: self.modes.mode(),
                    transforming: self.modes.is_transforming(),
                    planar_speed_m_s: f.planar_speed_m_s(),
                    motion_asked,
                })
            }
            (None, None) => ModeAdvice {
                mode: self.selector.choice(),
                speed_limit_m_s: 0.0,
                back_up_m_s: 0.0,
                reason: crate::mode_select::SelectReason::Keep,
            },
        };
        self.advice = Some(advice);
        if advice.back_up_m_s > 0.0 && motion_asked {
            return command
                .with_mode(advice.mode)
                .with_velocity([-advice.back_up_m_s, 0.0, 0.0]);
        }
        let [vx, vy, wz] = command.velocity();
        // Stopped for ground it cannot roll, the robot does not turn either: the selector owns
        // the motion until the transformation (a turn in place swings the scan off what it saw).
        let wz = if advice.speed_limit_m_s > 0.0 {
            wz
        } else {
            0.0
        };
        let planar = libm::sqrtf(vx * vx + vy * vy);
        let scale = if planar > advice.speed_limit_m_s {
            advice.speed_limit_m_s / planar
        } else {
            1.0
        };
        command
            .with_mode(advice.mode)
            .with_velocity([vx * scale, vy * scale, wz])
    }

    /// Phase 2: the checks of a valid frame (attitude, stance, joint tracking, stuck joints).
    /// Returns the tick's stance for the mode manager, `None` without a valid frame.
    fn run_checks<'f>(
        &mut self,
        inputs: &Inputs<'f>,
        latched: Option<Action>,
        found: &mut Findings,
    ) -> Option<stance::TickStance<'f>> {
        let mut tick_stance = stance::TickStance::new(inputs.frame?);
        let valid = tick_stance.valid_frame();
        checks::check_attitude(&valid, &mut found.flags);
        let transforming = self.modes.is_transforming();
        let set = if transforming {
            SupportSet::Any
        } else {
            mode::support_set(self.modes.mode())
        };
        self.margin_m = tick_stance.margin_m(set);
        let at_rest = inputs.command.is_some_and(|c| c.velocity() == [0.0; 3])
            && valid.frame().planar_speed_m_s() < STILL_SPEED_M_S;
        let support_expected =
            !transforming && (self.modes.mode() == LocomotionMode::Wheeled || at_rest);
        checks::check_stance(self.margin_m, support_expected, &mut found.flags);
        let tracked = !transforming && latched != Some(Action::Damp);
        let lagging = tracked
            && self.pipeline.last_targets().is_some_and(|t| {
                checks::tracking_error_present(&valid, t, checks::TRACKING_ERROR_LIMIT_RAD)
            });
        if self.tracking.update(self.now, lagging) {
            found.flags.raise(Condition::TrackingError);
        }
        // Joints that stopped moving: judged while the policy or a transformation drives (a stop's
        // hold asks for no motion), and reported until a reset.
        let stuck = match (latched, self.pipeline.last_targets()) {
            (None, Some(t)) => self.stuck.update(self.now, &valid, t),
            _ => {
                self.stuck.interrupt();
                self.stuck.any_stuck()
            }
        };
        if stuck {
            found.flags.raise(Condition::JointStuck);
        }
        if self.drives.update(&valid) {
            found.flags.raise(Condition::DriveFault);
        }
        Some(tick_stance)
    }

    /// Phase 3: the mode manager's plan (the policy, a transformation's trajectory, or an abort);
    /// while a stop is latched, the policy at zero velocity. `None` without a valid command.
    fn plan(
        &mut self,
        inputs: &Inputs<'_>,
        tick_stance: &mut stance::TickStance<'_>,
        latched: Option<Action>,
        found: &mut Findings,
    ) -> Option<Plan> {
        let command = inputs.command?;
        let last = self
            .pipeline
            .last_targets()
            .copied()
            .unwrap_or_else(|| mode::posture(self.modes.mode()));
        let plan = if latched.is_some() {
            Plan::Policy {
                mode: self.modes.mode(),
                hold_still: true,
            }
        } else {
            self.modes
                .plan(self.now, tick_stance, command.requested_mode(), &last)
        };
        if plan == Plan::Aborted {
            self.transform_aborted = true;
            found.flags.raise(Condition::TransformAborted);
        }
        if self.modes.refused() {
            found.flags.raise(Condition::TransformTimedOut);
        }
        Some(plan)
    }

    /// Phase 4: the policy, if the plan runs it (at zero velocity while a request is pending or a
    /// stop brakes), and the checks of its output. Returns its raw action when it is finite.
    fn infer(
        &mut self,
        inputs: &Inputs<'_>,
        plan: Option<Plan>,
        found: &mut Findings,
    ) -> Option<[f32; MAX_ACTION_DIM]> {
        self.reversing_m_s = None;
        let (Some(Plan::Policy { mode, hold_still }), Some(policy), Some(valid), Some(command)) =
            (plan, &self.policy, &inputs.frame, inputs.command)
        else {
            return None;
        };
        let mut target = if hold_still {
            [0.0; 3]
        } else {
            command.velocity()
        };
        let latched = self.failsafe.latched().is_some();
        let wheeled = mode == LocomotionMode::Wheeled;
        // Backwards the wheeled robot rolls straight (`crate::reverse`).
        if wheeled && target[0] < 0.0 {
            target = [target[0], 0.0, 0.0];
        }
        // A stop the fail-safe latched brakes as firmly as it always has, and so does the walking
        // policy; the rolling rider's commands ramp gently.
        let limits = if latched {
            // A latched stop brakes by the policy, at zero command, from wherever it reversed to.
            if self.ramp.velocity()[0] < 0.0 {
                self.ramp.reset();
            }
            &ramp::STOP_LIMITS
        } else if mode == LocomotionMode::Walking {
            &ramp::WALKING_LIMITS
        } else {
            &ramp::RIDE_LIMITS
        };
        let ramped = self.ramp.step(target, limits);
        if wheeled && !latched && ramped[0] < 0.0 {
            self.reversing_m_s = Some(ramped[0]);
            return None;
        }
        let command = command.with_velocity(ramped);
        let obs = self.pipeline.observation(valid, &command, mode);
        let mut raw = [0.0; MAX_ACTION_DIM];
        let ran = policy.infer(obs.as_slice(), &mut raw);
        if !ran || raw.iter().any(|a| !a.is_finite()) {
            found.flags.raise(Condition::PolicyNonFinite);
            found.fault = Some(StepFault::PolicyOutput);
            return None;
        }
        // An output pinned at the clip is not applied either: a healthy policy's raw actions are of
        // order one, and one tick of bang-bang targets already throws the legs about.
        if checks::saturation_present(&raw, policy.kind().action_dim()) {
            found.flags.raise(Condition::PolicySaturated);
            found.fault = Some(StepFault::PolicyOutput);
            return None;
        }
        Some(raw)
    }

    /// Phase 6 (after the fail-safe's decision, phase 5): carry the decision out.
    fn actuate(
        &mut self,
        decision: &Decision,
        inputs: &Inputs<'_>,
        plan: Option<Plan>,
        policy_targets: Option<[f32; MAX_ACTION_DIM]>,
        fault: Option<StepFault>,
    ) -> ActuatorFrame {
        let out = match decision.action {
            Action::Damp => {
                self.modes.cancel();
                self.handover_since = None;
                self.damp()
            }
            Action::SafeStop => {
                self.handover_since = None;
                self.safe_stop(decision, inputs.frame.map(|v| *v.frame()), policy_targets)
            }
            Action::Hold => {
                match plan {
                    // The trajectory ended this tick: the new mode's pipeline holds its posture.
                    Some(Plan::Finished { mode }) => {
                        self.pipeline.enter_mode(mode);
                        self.handover_since = Some(self.now);
                    }
                    // A transient fault: the trajectory waits at the targets held.
                    _ => self.modes.hold(self.now),
                }
                self.pipeline.hold(fault.unwrap_or(StepFault::PolicyOutput))
            }
            Action::None | Action::Warn => match (plan, policy_targets, self.reversing_m_s) {
                (
                    Some(Plan::Trajectory {
                        targets, moving, ..
                    }),
                    _,
                    _,
                ) => {
                    // A transformation starts and ends at rest: the command ramps up from zero after.
                    self.ramp.reset();
                    self.handover_since = None;
                    let out = with_posture_damping(self.pipeline.drive(targets));
                    if moving {
                        with_rolling_wheels(out)
                    } else {
                        out
                    }
                }
                (Some(Plan::Finished { mode }), _, _) => {
                    self.pipeline.enter_mode(mode);
                    self.handover_since = Some(self.now);
                    with_posture_damping(self.pipeline.drive(mode::posture(mode)))
                }
                (Some(Plan::Policy { mode, .. }), Some(raw), _) => {
                    self.act_handing_over(mode, &raw)
                }
                (Some(Plan::Policy { .. }), None, Some(vx_m_s)) => {
                    let last = self
                        .pipeline
                        .last_targets()
                        .copied()
                        .unwrap_or_else(|| mode::posture(LocomotionMode::Wheeled));
                    self.pipeline.drive(reverse::reverse_targets(&last, vx_m_s))
                }
                // Unreachable by construction (no plan means a missing input, which holds); hold.
                _ => self.pipeline.hold(fault.unwrap_or(StepFault::PolicyOutput)),
            },
        };
        if decision.action < Action::SafeStop {
            self.stop = StopPhase::Off;
        }
        out
    }

    /// The status word of the tick's output.
    fn status(&self, decision: &Decision, fault: Option<StepFault>) -> Status {
        Status {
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
        }
    }

    /// The policy's action, blended in from the posture while a transformation's hand-over runs:
    /// the new mode's policy does not stand where its posture stands (a standing walking student
    /// holds a thigh 0.35 rad off it), and taking its targets at once jolts the seat
    /// (`docs/design.md`, "Transformation").
    fn act_handing_over(
        &mut self,
        mode: LocomotionMode,
        raw: &[f32; MAX_ACTION_DIM],
    ) -> ActuatorFrame {
        let Some(since) = self.handover_since else {
            return self.pipeline.act(raw);
        };
        let share = mode::progress(self.now, since, mode::HANDOVER_TIME);
        if share >= 1.0 {
            self.handover_since = None;
            return self.pipeline.act(raw);
        }
        let s = mode::min_jerk(share);
        let posture = mode::posture(mode);
        self.pipeline.act_with(raw, |targets| {
            for (t, p) in targets.iter_mut().zip(&posture).take(NUM_POSITION_JOINTS) {
                *t = p + s * (*t - p);
            }
        })
    }

    /// On a reset request: start the pipeline and the checks' timers over, as at start-up, in the
    /// current mode. A stop being carried out continues until the fail-safe releases it.
    fn restart(&mut self) {
        self.pipeline.reset();
        self.ramp.reset();
        self.modes.cancel();
        self.modes.forgive();
        self.tracking.clear();
        self.stuck.clear();
        self.drives.clear();
        self.transform_aborted = false;
        self.handover_since = None;
    }

    fn safe_stop(
        &mut self,
        decision: &Decision,
        frame: Option<SensorFrame>,
        policy_targets: Option<[f32; MAX_ACTION_DIM]>,
    ) -> ActuatorFrame {
        // A dead drive found early in a transformation from walking hands the robot back to the
        // walking policy, as a push does: it balances on the feet that still carry the body, the
        // dead knee on its wheel, where a kneel from there into the wheeled posture tipped it over.
        let hand_back = self.stop == StopPhase::Off
            && self.drives.any_dead()
            && self.modes.can_hand_back(self.now);
        let was_transforming =
            (self.modes.is_transforming() || self.transform_aborted) && !hand_back;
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
        let mode = self.modes.mode();
        // A dead drive found mid-transformation kneels: neither the policy nor the pose held
        // counts on it.
        if was_transforming
            && self.drives.any_dead()
            && !matches!(self.stop, StopPhase::Kneeling { .. })
        {
            self.stop = StopPhase::Kneeling {
                from: last,
                since: self.now,
            };
        }
        if self.stop == StopPhase::Off {
            self.stop = if policy_trusted {
                StopPhase::Balancing { since: self.now }
            } else {
                StopPhase::Holding {
                    targets: if was_transforming {
                        last
                    } else {
                        mode::posture(mode)
                    },
                }
            };
        }
        if let StopPhase::Balancing { since } = self.stop {
            // Walking, the policy balances for as long as it is healthy; wheeled, it brakes until
            // the robot is still, then the posture holds on braked wheels (`safe_stop`).
            let braked_long = self
                .now
                .checked_since(since)
                .is_some_and(|d| d.total_micros() >= SAFE_STOP_BRAKE_TIME.total_micros());
            let still = frame.is_some_and(|f| f.planar_speed_m_s() < STILL_SPEED_M_S);
            let keeps_balancing = mode == LocomotionMode::Walking || (!braked_long && !still);
            // Walking on a dead hip, the posture is held on four feet: the policy, balancing, steps
            // on, and the free abduction lands its leg splayed (`docs/design.md`, "Dead drives").
            let hip_dead_walking =
                mode == LocomotionMode::Walking && self.drives.any_dead_of(JointKind::Hip);
            match policy_targets {
                // Handed back, the policy runs from the next tick on; this tick holds the targets.
                None if hand_back => {}
                Some(raw) if policy_trusted && keeps_balancing && !hip_dead_walking => {
                    if mode != LocomotionMode::Walking {
                        return self.pipeline.act(&raw);
                    }
                    let dead = *self.drives.dead();
                    return self
                        .pipeline
                        .act_with(&raw, |t| safe_stop::stand_dead_knees_on_wheels(t, &dead));
                }
                _ => {
                    self.stop = StopPhase::Holding {
                        targets: mode::posture(mode),
                    }
                }
            }
        }
        let targets = match self.stop {
            StopPhase::Holding { targets } => targets,
            StopPhase::Kneeling { from, since } => safe_stop::kneel_targets(&from, since, self.now),
            _ => last,
        };
        // Position targets towards the posture at the rate limit, wheel targets braked to zero.
        let mut t = targets;
        if mode == LocomotionMode::Walking && !matches!(self.stop, StopPhase::Kneeling { .. }) {
            safe_stop::stand_dead_knees_on_wheels(&mut t, self.drives.dead());
        }
        t[NUM_POSITION_JOINTS..].fill(0.0);
        with_posture_damping(self.pipeline.drive(t))
    }

    fn damp(&mut self) -> ActuatorFrame {
        let mut out = self.pipeline.hold(StepFault::PolicyOutput);
        for ((kp, kd), j) in out
            .kp_nm_rad
            .iter_mut()
            .zip(&mut out.kd_nm_s_rad)
            .zip(&JOINTS)
        {
            if j.is_position() {
                *kp = 0.0;
                *kd = DAMP_KD_NM_S_RAD;
            }
        }
        out.wheel_velocity_target_rad_s = [0.0; 4];
        out
    }
}

/// Raises the leg joints' damping to [`POSTURE_KD_NM_S_RAD`] (steering and wheels unchanged).
fn with_posture_damping(mut out: ActuatorFrame) -> ActuatorFrame {
    for (kd, j) in out.kd_nm_s_rad.iter_mut().zip(&JOINTS) {
        if j.is_position() && j.kind != JointKind::Upper2 {
            *kd = kd.max(POSTURE_KD_NM_S_RAD);
        }
    }
    out
}

/// Lowers the wheels' damping to [`TRANSFORM_WHEEL_KD_NM_S_RAD`], so they roll at the trajectory's
/// rates with the body as the legs move it over the ground instead of skidding.
fn with_rolling_wheels(mut out: ActuatorFrame) -> ActuatorFrame {
    for (kd, j) in out.kd_nm_s_rad.iter_mut().zip(&JOINTS) {
        if !j.is_position() {
            *kd = TRANSFORM_WHEEL_KD_NM_S_RAD;
        }
    }
    out
}
