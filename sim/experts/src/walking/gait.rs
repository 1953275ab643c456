//! Walking: a trot whose stance legs carry the body by ground-reaction forces folded into their
//! targets, and whose swing legs step to Raibert footholds on the terrain's height.
//!
//! - **Gait** (as unitree_guide's trot): the controller's trot clock ([`controller::gait`]), the
//!   diagonal pairs half a cycle apart, each foot on the ground for 11 of its 18 ticks, so both
//!   pairs stand together twice a cycle. With a zero command the clock runs on to such a moment and
//!   stops: the robot then stands on four feet ([`super::StandingBalance`]'s wrench). The expert
//!   steps by the clock the policy observes, so its labels follow the gait being walked whoever
//!   drives.
//! - **Stance**: the body wrench is the weight, PD on the height over the stance feet and on roll
//!   and pitch, and the command's velocity and yaw rate tracked by force; it is spread over the
//!   stance feet and folded into their targets (`q_IK + tau / kp`), where `q_IK` puts each foot
//!   where it is in the base frame one tick ahead along the command.
//! - **Swing**: from the lift-off point to a foothold under the hip at touch-down plus
//!   `v T_stance / 2 + k (v - v_command)` (Raibert with velocity feedback), its height the terrain's
//!   there; the apex clears the higher of lift-off and touch-down by [`GaitParams::step_height_m`]
//!   (quad-sdk); a swing down a tread ends its move across early and comes straight down
//!   ([`GaitParams::swing_reach_fraction`]).

use controller::gait::{Gait, GaitClock};
use controller::layout::WALKING_POSE_RAD;
use controller::layout::{
    JOINTS, JointKind, LEGS, NUM_JOINTS, NUM_LEGS, WALKING_ACTION_SCALE, WALKING_JOINTS,
};
use rapier3d::math::{Pose, Rotation, Vector};

use super::foothold::{EdgeSearch, off_edges_with};
use super::forces::{Wrench, distribute};
use super::kinematics::{foot_m, leg_joints, solve_foot};
use super::standing::{
    BalanceGains, attitude_torque_nm, feet_in_world, fold_load, mass_and_com,
    posture_height_over_feet_m,
};
use sim_core::closed_loop::rpy;
use sim_core::world::{GRAVITY_M_S2, SimWorld};

/// The trot's steps (its timing is the controller's trot clock, [`controller::gait`]). Each default
/// below was chosen by a measurement; the sweeps behind them are in `docs/design.md`, "The walking
/// expert's parameters".
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GaitParams {
    /// Clearance of the swing apex above the higher of lift-off and touch-down, m (0.08).
    pub step_height_m: f32,
    /// The same over flat ground (no rise of `FLAT_RELIEF_M` between neighbouring samples near the
    /// body, `largest_rise_near_m`, nor along the swing above its lower end), m (0.04). The swing legs' vertical motion is what the seat
    /// feels most while walking on flat ground: their reaction on the body at the trot's 5.6 Hz
    /// touch-down rate, where ISO 2631-1's `W_k` weights most (`docs/design.md`, "Ride comfort").
    pub flat_step_height_m: f32,
    /// Raibert's velocity feedback on the foothold, s (0.05).
    pub velocity_feedback_s: f32,
    /// Gain from the velocity error to the planar force, 1/s (3: about a third of a second).
    pub velocity_gain_per_s: f32,
    /// Gain from the yaw-rate error to the yaw torque, N m s/rad (80).
    pub yaw_rate_gain_nm_s_rad: f32,
    /// How many ticks ahead along the command the stance legs hold the base (2).
    pub lead_ticks: f32,
    /// Largest distance of a foothold from the neutral one under the hip, m (0.25; MIT's 0.3).
    pub max_step_m: f32,
    /// The command the trot follows, at most: forward and backward speed m/s, lateral speed m/s, yaw
    /// rate rad/s ((1.0, 0.5, 0.8): what its steps reach; beyond, it walks at these and the tracking
    /// error shows the rest).
    pub max_command: [f32; 3],
    /// Move footholds that land on a step's or a box's edge to flat ground nearby
    /// ([`super::foothold::off_edges`]; true).
    pub avoid_edges: bool,
    /// How far below its current height a stance foot that is still above the ground is held each
    /// tick, m (0.02, 1 m/s at 50 Hz): a touch-down that came late on a lower step reaches down
    /// instead of being held in the air while the clock loads it (a swing should end at contact, not
    /// at a planned height). 0 holds it where it is; `f32::INFINITY` puts it on the ground at once.
    pub reach_down_m: f32,
    /// A stance foot that carries no load yet (a late touch-down, under `UNLOADED_FOOT_N`) reaches
    /// down over the foothold its swing aimed at, not where it is, where the ground near is not flat
    /// (true; on flat ground it drifted the trot sideways at 1 m/s): held where it was, such a
    /// foot drifted with its leg's lag past the tread it aimed at. Over seeds 1-200 of the noisy
    /// staircase (tread 0.28 m) the falls at 0.15 / 0.18 m went from 1 / 6 to 0 / 3, at 0.23 m from 27
    /// to 36 (the climb stalls there either way)
    /// (`docs/design.md`, "The walking expert's parameters").
    pub reach_at_foothold: bool,
    /// Lift the swing apex over the highest ground between lift-off and touch-down (a box between
    /// two lower cells), not only over the higher end (true; it pays together with
    /// [`Self::avoid_edges`]).
    pub clear_path: bool,
    /// How much of the terrain's slope under the body (`terrain_pitch_rad`, a line fitted to the
    /// ground along the heading), the base pitches to (0: level; 1: parallel to the fitted
    /// ground), so that on a flight of stairs the front legs reach the higher steps and the hind
    /// legs the lower ones (MIT Cheetah's body orientation from the terrain's plane; 1.0, which pays
    /// only with [`Self::stair_max_speed_m_s`]).
    pub terrain_pitch_gain: f32,
    /// The slope the base does not follow, rad (0.1): the pitch is the gain times the slope beyond
    /// it, so the cells of a boxes field (their hip lines' heights differ by a few cm) leave the
    /// base level and only stairs and slopes pitch it.
    pub terrain_pitch_deadband_rad: f32,
    /// The most the base pitches nose up to follow the terrain (climbing), rad (0.5: a 0.18 m /
    /// 0.28 m flight rises at 0.57 rad; less stalls a slow climb with the hind legs stretched at the
    /// first riser). The fail-safe measures tilt from the ground's pitch (`docs/design.md`, "Tilt on
    /// stairs").
    pub max_terrain_pitch_rad: f32,
    /// The same nose down (descending), rad (0.3: more runs the descents faster and tips the base at
    /// the flight's foot).
    pub max_terrain_pitch_down_rad: f32,
    /// Walk ([`Gait::Walk`], one foot at a time) where a step is near (`steps_near`), trot
    /// elsewhere, when the expert steps its own clock ([`WalkingExpert::tick`]; false: the walk
    /// does not yet climb: `docs/design.md`, "Staircase", "The walk, tried").
    pub stair_walk: bool,
    /// The fastest the walk goes forward or back, m/s (0.3: a 0.28 m tread per 0.96 s cycle).
    pub walk_max_speed_m_s: f32,
    /// How far the walk carries its centre of mass toward the side that stays down, as a fraction
    /// of half the distance between the left and right feet (0.5).
    pub sway_fraction: f32,
    /// Gain from the centre of mass's lateral distance to the walk's target to a planar force per
    /// unit mass, 1/s^2 (25).
    pub com_lateral_gain_per_s2: f32,
    /// The same along the heading, toward the middle of the feet, 1/s^2 (10).
    pub com_forward_gain_per_s2: f32,
    /// The least distance from a walk's foothold to an edge, m (0.10).
    pub walk_edge_margin_m: f32,
    /// How far a walk's foothold may move to keep that margin, m (0.15).
    pub walk_edge_search_m: f32,
    /// The part of a swing that steps down a tread (touch-down more than `STEP_RISE_M` below
    /// lift-off) over which the foot moves across, the rest going straight down onto the foothold
    /// (1: across until touch-down; 0.5). Such a swing lands where it was planned although the
    /// joints lag their targets, beyond the nosing of the tread it leaves; other swings move
    /// across until touch-down.
    pub swing_reach_fraction: f32,
    /// The fastest the expert walks forward or sideways where a step is near (`steps_near`), on
    /// either gait, m/s (0.3): the command is a wish on stairs, not an order.
    pub stair_max_speed_m_s: f32,
    /// The planar velocity gain where a step is near, 1/s (3.0, half of
    /// [`Self::velocity_gain_per_s`]): the stance pair pushes less hard towards the commanded
    /// velocity, so a descent that runs ahead of it brakes over more steps instead of with a hard
    /// push from two feet at the tread's edge (it slows the climb).
    pub stair_velocity_gain_per_s: f32,
    /// Move a trot's foothold off an edge preferring the walking direction
    /// ([`super::foothold::EdgeSearch::toward`]: a foothold short of a riser moves up onto the next
    /// tread, not back from it; true), instead of to the nearest flat spot.
    pub edges_toward_motion: bool,
    /// The fastest the expert climbs where the steps near go only up in the walking direction, m/s,
    /// and its velocity gain there, 1/s ((0.4, 6.0)): [`Self::stair_max_speed_m_s`] and
    /// [`Self::stair_velocity_gain_per_s`] then hold only for flights that go down (ahead, or just
    /// walked down). A slow climb is a marginal one: the expert's clones, whose targets are a few
    /// hundredths of a radian off its own, stalled at the first risers where the expert crept up at
    /// 0.3 m/s with half the gain (`docs/design.md`, "Staircase"). Rises over
    /// [`Self::stair_climb_max_rise_m`] keep the slow limits.
    pub stair_climb: (f32, f32),
    /// The tallest rise climbed with [`Self::stair_climb`]'s limits, m (0.20): the trot does not
    /// climb 0.23 m risers, and pushed at 0.4 m/s it falls there instead of stopping short.
    pub stair_climb_max_rise_m: f32,
}

impl Default for GaitParams {
    fn default() -> Self {
        Self {
            step_height_m: 0.08,
            flat_step_height_m: 0.04,
            velocity_feedback_s: 0.05,
            velocity_gain_per_s: 6.0,
            yaw_rate_gain_nm_s_rad: 80.0,
            lead_ticks: 2.0,
            max_step_m: 0.25,
            max_command: [1.0, 0.5, 0.8],
            avoid_edges: true,
            reach_down_m: 0.02,
            reach_at_foothold: true,
            clear_path: true,
            terrain_pitch_gain: 1.0,
            terrain_pitch_deadband_rad: 0.1,
            max_terrain_pitch_rad: 0.5,
            max_terrain_pitch_down_rad: 0.3,
            stair_walk: false,
            walk_max_speed_m_s: 0.3,
            sway_fraction: 0.5,
            com_lateral_gain_per_s2: 25.0,
            com_forward_gain_per_s2: 10.0,
            walk_edge_margin_m: 0.10,
            walk_edge_search_m: 0.15,
            swing_reach_fraction: 0.5,
            stair_max_speed_m_s: 0.3,
            stair_velocity_gain_per_s: 3.0,
            edges_toward_motion: true,
            stair_climb: (0.4, 6.0),
            stair_climb_max_rise_m: 0.20,
        }
    }
}

impl GaitParams {
    /// The expert as the shipped walking teacher was cloned from it (before the swings down a
    /// tread, the stair speed and gain, the steeper pitch up a flight, the forward search off
    /// edges, the lower swings on flat ground and the reach down over the planned foothold): for
    /// comparing that clone with its expert.
    pub fn as_first_cloned() -> Self {
        Self {
            swing_reach_fraction: 1.0,
            reach_at_foothold: false,
            stair_max_speed_m_s: f32::INFINITY,
            stair_velocity_gain_per_s: Self::default().velocity_gain_per_s,
            terrain_pitch_gain: 0.75,
            max_terrain_pitch_rad: 0.3,
            edges_toward_motion: false,
            stair_climb: (f32::INFINITY, Self::default().velocity_gain_per_s),
            flat_step_height_m: Self::default().step_height_m,
            ..Self::default()
        }
    }
}

/// The policy tick the trot clock counts, s (the controller's period; a division of whole numbers,
/// so exactly `0.02_f32`).
const CONTROL_TICK_S: f32 = controller::time::CONTROL_PERIOD.total_micros() as f32 / 1.0e6;

/// The walking expert: a stateful controller (its gait clock and each swing's lift-off point), to
/// be reset at every episode start.
#[derive(Clone, Debug, Default)]
pub struct WalkingExpert {
    /// Balance gains (shared with the standing balance).
    pub gains: BalanceGains,
    /// Gait.
    pub gait: GaitParams,
    clock: GaitClock,
    swing_from: [Option<Vector>; NUM_LEGS],
    /// Per leg, the touch-down its last swing aimed at, kept until the foot carries a load
    /// ([`GaitParams::reach_at_foothold`]).
    touch_down: [Option<Vector>; NUM_LEGS],
}

/// What the expert decided in a tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WalkingTick {
    /// Joint targets (rad; wheels rad/s).
    pub targets: [f32; NUM_JOINTS],
    /// Which feet are meant to be on the ground.
    pub stance: [bool; NUM_LEGS],
    /// The gait clock the tick was planned by.
    pub clock: GaitClock,
    /// Per swinging leg, the touch-down point its swing aims at (world, foot-ball centre, m).
    pub footholds: [Option<[f32; 3]>; NUM_LEGS],
}

impl WalkingExpert {
    /// Forgets the gait (a new episode).
    pub fn reset(&mut self) {
        self.clock = GaitClock::new();
        self.swing_from = [None; NUM_LEGS];
        self.touch_down = [None; NUM_LEGS];
    }

    /// The gait clock of the last tick.
    pub fn clock(&self) -> GaitClock {
        self.clock
    }

    /// The targets for a tick of `tick_s` under the command `(vx m/s, vy m/s, yaw rate rad/s)` in
    /// the body frame, stepping the expert's own trot clock as a controller's pipeline would.
    pub fn tick(&mut self, world: &SimWorld, command: [f32; 3], tick_s: f32) -> WalkingTick {
        let mut clock = self.clock;
        let v = world.base_velocity();
        if self.gait.stair_walk {
            let pose = world.base_pose();
            let heading = Rotation::from_rotation_z(rpy(pose.rotation)[2]);
            let gait = if steps_near(world, pose.translation, heading) {
                Gait::Walk
            } else {
                Gait::Trot
            };
            clock.switch_to(gait);
        }
        clock.advance_recovering(command, (v.x * v.x + v.y * v.y).sqrt());
        self.follow(world, command, clock, tick_s)
    }

    /// The targets for a tick of `tick_s` under the command, stepping by `clock`: the trot clock of
    /// this tick, as the controller's pipeline stepped it ([`controller::Pipeline::gait_clock`]).
    pub fn follow(
        &mut self,
        world: &SimWorld,
        command: [f32; 3],
        clock: GaitClock,
        tick_s: f32,
    ) -> WalkingTick {
        let (gait, g) = (self.gait, self.gains);
        let pose = world.base_pose();
        let (q, _) = world.joint_state();
        let v = world.base_velocity();
        let w = world.base_angular_velocity();
        let rpy_rad = rpy(pose.rotation);
        let yaw = rpy_rad[2];
        let (mass, com) = mass_and_com(world);
        let heading = Rotation::from_rotation_z(yaw);
        let pitch_target_rad = self.pitch_target_rad(world, pose.translation, heading);
        let [tilt_x, tilt_y] = attitude_torque_nm(&g, rpy_rad, pitch_target_rad, w);
        let walking = clock.gait() == Gait::Walk;
        let steps = StepsNear::measure(world, pose.translation, heading);
        let rise_near_m = steps.largest_m();
        let stairs = if rise_near_m <= STEP_RISE_M {
            StairsNear::None
        } else if steps.descending(command[0]) || steps.up_m > gait.stair_climb_max_rise_m {
            StairsNear::Down
        } else {
            StairsNear::Up
        };
        let (command, velocity_gain_per_s) = self.limited_command(command, walking, stairs);
        let timing = clock.timing();
        let period_s = f32::from(timing.period_ticks) * CONTROL_TICK_S;
        let swing_s = f32::from(timing.period_ticks - timing.stance_ticks) * CONTROL_TICK_S;
        let v_cmd = heading * Vector::new(command[0], command[1], 0.0);

        // The clock: runs while the command moves, then on to a four-foot moment, where it stops.
        let moving = GaitClock::commands_motion(command);
        self.clock = clock;
        let stance: [bool; NUM_LEGS] = core::array::from_fn(|l| clock.in_stance(l));

        let feet_world = feet_in_world(world, &q);
        let nominal_height_m = posture_height_over_feet_m();
        let stance_feet: Vec<usize> = (0..NUM_LEGS).filter(|&l| stance[l]).collect();
        let height_error =
            stance_ground_m(&feet_world, &stance_feet) + nominal_height_m - pose.translation.z;

        // The stance wrench and its forces.
        let mut planar = (v_cmd - Vector::new(v.x, v.y, 0.0)) * (mass * velocity_gain_per_s)
            - Vector::new(v.x, v.y, 0.0) * if moving { 0.0 } else { g.planar_damping_n_s_m };
        if walking && clock.stepping() {
            planar += self.walk_com_force_n(&feet_world, com, heading, &clock) * mass;
        }
        let wrench = Wrench {
            force_n: [
                planar.x,
                planar.y,
                mass * GRAVITY_M_S2 + g.height_n_m * height_error - g.height_damping_n_s_m * v.z,
            ],
            torque_nm: [
                tilt_x,
                tilt_y,
                gait.yaw_rate_gain_nm_s_rad * (command[2] - w.z),
            ],
        };
        let points: Vec<[f32; 3]> = stance_feet
            .iter()
            .map(|&l| (feet_world[l] - com).to_array())
            .collect();
        let forces = distribute(&wrench, &points, g.friction, g.min_normal_n);

        // The base `lead_ticks` ahead along the command, at the stance height, level in roll and
        // pitched with the terrain: where the stance feet are held from.
        let lead_s = gait.lead_ticks * tick_s;
        let ahead = Pose::from_parts(
            pose.translation + Vector::new(v_cmd.x * lead_s, v_cmd.y * lead_s, height_error),
            Rotation::from_rotation_z(yaw + command[2] * lead_s)
                * Rotation::from_rotation_y(pitch_target_rad),
        );
        let swing = SwingPlan {
            yaw,
            yaw_rate_rad_s: command[2],
            v_cmd,
            swing_s,
            stance_s: period_s - swing_s,
            walking,
            flat_near: rise_near_m < FLAT_RELIEF_M,
        };
        let legs = LegPlan {
            ahead,
            pose,
            stance,
            feet_world,
            stance_feet: &stance_feet,
            forces: &forces,
        };
        let (targets, footholds) = self.leg_targets(world, &q, &clock, &swing, &legs);
        WalkingTick {
            targets,
            stance,
            clock,
            footholds,
        }
    }

    /// Every leg's joint targets this tick, and each swinging foot's planned touch-down: a stance
    /// foot held (from the base `legs.ahead`, or where it is if a walk's foot carries no load) with
    /// its share of the stance forces folded in, a swinging foot along its path.
    fn leg_targets(
        &mut self,
        world: &SimWorld,
        q: &[f32; NUM_JOINTS],
        clock: &GaitClock,
        swing: &SwingPlan,
        legs: &LegPlan<'_>,
    ) -> ([f32; NUM_JOINTS], [Option<[f32; 3]>; NUM_LEGS]) {
        let (gait, g) = (self.gait, self.gains);
        let mut targets = WALKING_POSE_RAD;
        let mut footholds = [None; NUM_LEGS];
        for (l, &leg) in LEGS.iter().enumerate() {
            let foot_target_world = if legs.stance[l] {
                self.swing_from[l] = None;
                if world.contacts().feet_n[l] >= UNLOADED_FOOT_N {
                    self.touch_down[l] = None;
                }
                let planned = if gait.reach_at_foothold && !swing.flat_near {
                    self.touch_down[l]
                } else {
                    None
                };
                reached_down(world, l, legs.feet_world[l], planned, gait.reach_down_m)
            } else {
                let (p, foothold) = self.swing_target(world, l, clock, legs.feet_world[l], swing);
                footholds[l] = Some(foothold.to_array());
                self.touch_down[l] = Some(foothold);
                p
            };
            // A walk's stance foot that carries no load is held where it is, not swept back with
            // the base's lead.
            let unloaded = swing.walking && world.contacts().feet_n[l] < UNLOADED_FOOT_N;
            let target_base = if legs.stance[l] && !unloaded {
                legs.ahead
            } else {
                legs.pose
            };
            let in_base = target_base.inverse_transform_point(foot_target_world);
            let (solved, _) = solve_foot(leg, in_base.to_array(), q);
            for &j in &leg_joints(leg) {
                targets[j] = within_reach(j, solved[j]);
            }
            if let Some(k) = legs.stance_feet.iter().position(|&s| s == l) {
                fold_load(
                    world,
                    q,
                    leg,
                    legs.forces[k],
                    g.max_offset_rad,
                    &mut targets,
                );
            }
        }
        (targets, footholds)
    }

    /// The base pitch to hold, rad (nose down positive): a share of the terrain's slope ahead
    /// beyond a dead band, within the gait's limits.
    fn pitch_target_rad(&self, world: &SimWorld, position: Vector, heading: Rotation) -> f32 {
        let gait = self.gait;
        let slope_rad = terrain_pitch_rad(world, position, heading);
        let beyond_rad = slope_rad
            - slope_rad.clamp(
                -gait.terrain_pitch_deadband_rad,
                gait.terrain_pitch_deadband_rad,
            );
        (gait.terrain_pitch_gain * beyond_rad)
            .clamp(-gait.max_terrain_pitch_rad, gait.max_terrain_pitch_down_rad)
    }

    /// The command within the gait's limits (the walk's, and the stairs' where `stairs` are near)
    /// and the velocity loop's gain there, 1/s.
    fn limited_command(
        &self,
        command: [f32; 3],
        walking: bool,
        stairs: StairsNear,
    ) -> ([f32; 3], f32) {
        let gait = self.gait;
        let mut max_command = gait.max_command;
        let mut cap = |speed_m_s: f32| {
            max_command[0] = max_command[0].min(speed_m_s);
            max_command[1] = max_command[1].min(speed_m_s);
        };
        if walking {
            cap(gait.walk_max_speed_m_s);
        }
        let (stair_speed_m_s, stair_gain_per_s) = match stairs {
            StairsNear::None => (f32::INFINITY, gait.velocity_gain_per_s),
            StairsNear::Down => (gait.stair_max_speed_m_s, gait.stair_velocity_gain_per_s),
            StairsNear::Up => gait.stair_climb,
        };
        // A stair speed at or above the gait's own limit leaves the stairs unlimited (the gain too).
        let on_stairs = stair_speed_m_s < gait.max_command[0];
        if on_stairs {
            cap(stair_speed_m_s);
        }
        let velocity_gain_per_s = if on_stairs {
            stair_gain_per_s
        } else {
            gait.velocity_gain_per_s
        };
        let command = core::array::from_fn(|k| command[k].clamp(-max_command[k], max_command[k]));
        (command, velocity_gain_per_s)
    }

    /// The walk's pull on the centre of mass, per kg: toward the middle of the feet along the
    /// heading, and toward the side that stays down across it.
    fn walk_com_force_n(
        &self,
        feet_world: &[Vector; NUM_LEGS],
        com: Vector,
        heading: Rotation,
        clock: &GaitClock,
    ) -> Vector {
        let gait = self.gait;
        let middle = feet_world.iter().fold(Vector::ZERO, |a, p| a + *p) / 4.0;
        let left_mid = (feet_world[0] + feet_world[2]) / 2.0;
        let right_mid = (feet_world[1] + feet_world[3]) / 2.0;
        let half_width = (left_mid - right_mid) / 2.0;
        let target = middle + half_width * (gait.sway_fraction * sway_side(clock));
        let error = target - com;
        let forward = heading * Vector::X;
        let left = heading * Vector::Y;
        let along = error.dot(forward);
        let across = error.dot(left);
        forward * (gait.com_forward_gain_per_s2 * along)
            + left * (gait.com_lateral_gain_per_s2 * across)
    }

    /// Swinging foot `l`'s target one tick ahead and its touch-down point: under the hip where the
    /// base will be at touch-down plus Raibert's terms, moved off edges, along a path that clears
    /// the ground between lift-off and touch-down.
    fn swing_target(
        &mut self,
        world: &SimWorld,
        l: usize,
        clock: &GaitClock,
        foot_now: Vector,
        plan: &SwingPlan,
    ) -> (Vector, Vector) {
        let gait = self.gait;
        let v = world.base_velocity();
        let (s, per_tick) = clock.swing_progress(l);
        let from = *self.swing_from[l].get_or_insert(foot_now);
        let remaining_s = (1.0 - s) * plan.swing_s;
        let neutral = foot_m(LEGS[l], &WALKING_POSE_RAD);
        let yaw_then = plan.yaw + plan.yaw_rate_rad_s * remaining_s;
        let body_then = world.base_pose().translation + plan.v_cmd * remaining_s;
        let under_hip = body_then
            + Rotation::from_rotation_z(yaw_then) * Vector::new(neutral[0], neutral[1], 0.0);
        let raibert = plan.v_cmd * (0.5 * plan.stance_s)
            + (Vector::new(v.x, v.y, 0.0) - plan.v_cmd) * gait.velocity_feedback_s;
        let mut xy = under_hip + raibert.clamp_length_max(gait.max_step_m);
        if gait.avoid_edges {
            let search = if plan.walking {
                EdgeSearch {
                    margin_m: gait.walk_edge_margin_m,
                    search_m: gait.walk_edge_search_m,
                    toward: [0.0, 0.0],
                }
            } else {
                let speed = plan.v_cmd.length();
                let toward = if gait.edges_toward_motion && speed > 0.05 {
                    [plan.v_cmd.x / speed, plan.v_cmd.y / speed]
                } else {
                    [0.0, 0.0]
                };
                EdgeSearch {
                    toward,
                    ..EdgeSearch::TROT
                }
            };
            (xy.x, xy.y) = off_edges_with(&world.terrain, xy.x, xy.y, search);
        }
        let radius = foot_radius_m(world, l);
        let to = Vector::new(xy.x, xy.y, world.terrain.height_at(xy.x, xy.y) + radius);
        // One tick ahead along a smooth path with the apex over the higher end.
        let s_next = (s + per_tick).min(1.0);
        let smooth = smoothstep(s_next);
        let reach_fraction = if from.z - to.z > STEP_RISE_M {
            gait.swing_reach_fraction
        } else {
            1.0
        };
        let across = (s_next / reach_fraction).min(1.0);
        let mut p = from + (to - from) * smoothstep(across);
        let base_z = from.z + (to.z - from.z) * smooth;
        let top = if gait.clear_path {
            highest_along(world, from, to, radius).max(from.z.max(to.z))
        } else {
            from.z.max(to.z)
        };
        // The low clearance only over flat ground, away from steps.
        let flat = plan.flat_near && top - from.z.min(to.z) < FLAT_RELIEF_M;
        let clearance = if flat {
            gait.flat_step_height_m
        } else {
            gait.step_height_m
        };
        let apex = clearance + top - base_z;
        p.z = base_z + apex * (core::f32::consts::PI * s_next).sin();
        (p, to)
    }

    /// [`Self::follow`]'s targets as the walking teacher's raw action (hips, thighs, calves:
    /// `(target - offset) / 0.1`); the controller clips it to +-10.
    pub fn action(
        &mut self,
        world: &SimWorld,
        command: [f32; 3],
        clock: GaitClock,
        tick_s: f32,
    ) -> [f32; 12] {
        let t = self.follow(world, command, clock, tick_s).targets;
        core::array::from_fn(|i| {
            let j = WALKING_JOINTS[i];
            (t[j] - WALKING_POSE_RAD[j]) / WALKING_ACTION_SCALE
        })
    }
}

/// The ground's slope under the body along `heading`, as a nose-down pitch, rad: the slope of the
/// least-squares line through the terrain's height along the heading, sampled every
/// [`PITCH_SAMPLE_M`] from [`PITCH_REACH_M`] behind the hind hips' line to as far ahead of the
/// front hips' line, at both sides (a plane fitted to the ground under the body, as OCS2's
/// perceptive controller aligns the base: on stairs it follows the flight's slope smoothly instead
/// of jumping tread by tread).
fn terrain_pitch_rad(world: &SimWorld, base: Vector, heading: Rotation) -> f32 {
    let front = foot_m(LEGS[0], &WALKING_POSE_RAD);
    let rear = foot_m(LEGS[2], &WALKING_POSE_RAD);
    let (from, to) = (rear[0] - PITCH_REACH_M, front[0] + PITCH_REACH_M);
    let n = ((to - from) / PITCH_SAMPLE_M).round() as usize;
    let (mut sx, mut sz, mut sxx, mut sxz, mut count) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for k in 0..=n {
        let x_m = from + (to - from) * k as f32 / n as f32;
        for y_m in [-front[1].abs(), front[1].abs()] {
            let p = base + heading * Vector::new(x_m, y_m, 0.0);
            let z = world.terrain.height_at(p.x, p.y);
            sx += x_m;
            sz += z;
            sxx += x_m * x_m;
            sxz += x_m * z;
            count += 1.0;
        }
    }
    let slope = (count * sxz - sx * sz) / (count * sxx - sx * sx);
    (-slope).atan()
}

/// Which side the walk leans its centre of mass to at this tick, in `[-1, 1]`: toward the left feet
/// (+1) while a right foot swings, toward the right feet (-1) while a left foot swings, and from one
/// to the other (smoothly) over the four-foot pause between the sides. 0 for a trot.
fn sway_side(clock: &GaitClock) -> f32 {
    let timing = clock.timing();
    if clock.gait() != Gait::Walk {
        return 0.0;
    }
    // A left leg (FL, RL) swinging leans the body right.
    let lean = |l: usize| if l.is_multiple_of(2) { -1.0 } else { 1.0 };
    let (mut next, mut until) = (0, u8::MAX);
    let (mut prev, mut since) = (0, u8::MAX);
    for l in 0..NUM_LEGS {
        let t = clock.leg_tick(l);
        if t >= timing.stance_ticks {
            return lean(l);
        }
        if timing.stance_ticks - t < until {
            (next, until) = (l, timing.stance_ticks - t);
        }
        if t < since {
            (prev, since) = (l, t);
        }
    }
    let f = f32::from(since) / f32::from(since + until);
    lean(prev) + (lean(next) - lean(prev)) * smoothstep(f)
}

/// The smooth step from 0 at `s = 0` to 1 at `s = 1`, flat at both ends: `s^2 (3 - 2 s)`.
fn smoothstep(s: f32) -> f32 {
    s * s * (3.0 - 2.0 * s)
}

/// The largest rise between neighbouring terrain samples near the body, m: along the heading from
/// [`STEP_LOOK_BEHIND_M`] behind the base to [`STEP_LOOK_AHEAD_M`] ahead, on the middle line and both
/// feet's lines. Above [`STEP_RISE_M`] a step is near; below [`FLAT_RELIEF_M`] the ground is flat.
fn largest_rise_near_m(world: &SimWorld, base: Vector, heading: Rotation) -> f32 {
    StepsNear::measure(world, base, heading).largest_m()
}

/// Which stairs are near the body, for the stair speed and gain ([`GaitParams::stair_climb`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum StairsNear {
    /// No step near.
    None,
    /// A step down in the walking direction (whatever else is near).
    Down,
    /// Steps near, all up in the walking direction.
    Up,
}

/// The largest steps up and down between neighbouring ground samples near the body, each
/// [`PATH_SAMPLE_M`] apart from [`STEP_LOOK_BEHIND_M`] behind the base to [`STEP_LOOK_AHEAD_M`]
/// ahead along the heading, on the middle line and both feet's lines.
#[derive(Clone, Copy, Debug, PartialEq)]
struct StepsNear {
    /// The largest rise along the heading, m (>= 0).
    up_m: f32,
    /// The largest drop along the heading, m (>= 0).
    down_m: f32,
}

impl StepsNear {
    fn measure(world: &SimWorld, base: Vector, heading: Rotation) -> Self {
        let n = ((STEP_LOOK_AHEAD_M + STEP_LOOK_BEHIND_M) / PATH_SAMPLE_M).round() as usize;
        let half_width = foot_m(LEGS[0], &WALKING_POSE_RAD)[1].abs();
        let mut steps = Self {
            up_m: 0.0,
            down_m: 0.0,
        };
        for y_m in [-half_width, 0.0, half_width] {
            let height = |k: usize| {
                let x_m = -STEP_LOOK_BEHIND_M + k as f32 * PATH_SAMPLE_M;
                let p = base + heading * Vector::new(x_m, y_m, 0.0);
                world.terrain.height_at(p.x, p.y)
            };
            let mut last = height(0);
            for k in 1..=n {
                let h = height(k);
                steps.up_m = steps.up_m.max(h - last);
                steps.down_m = steps.down_m.max(last - h);
                last = h;
            }
        }
        steps
    }

    /// The largest step either way, m.
    fn largest_m(self) -> f32 {
        self.up_m.max(self.down_m)
    }

    /// Whether a step near goes down for a walk forward (`forward_m_s >= 0`) or backward.
    fn descending(self, forward_m_s: f32) -> bool {
        let down_m = if forward_m_s >= 0.0 {
            self.down_m
        } else {
            self.up_m
        };
        down_m > STEP_RISE_M
    }
}

/// Whether the ground near the body has a step ([`largest_rise_near_m`] above [`STEP_RISE_M`]).
fn steps_near(world: &SimWorld, base: Vector, heading: Rotation) -> bool {
    largest_rise_near_m(world, base, heading) > STEP_RISE_M
}

/// A walk's stance foot pressed by less than this is unloaded, N (held where it is, not swept back
/// with the base's lead: in a 41-tick stance an unloaded foot swept at the lead drifts 0.5 m).
const UNLOADED_FOOT_N: f32 = 20.0;

/// How far ahead of the base [`steps_near`] looks, m.
const STEP_LOOK_AHEAD_M: f32 = 1.0;

/// How far behind the base [`steps_near`] looks, m.
const STEP_LOOK_BEHIND_M: f32 = 0.8;

/// A rise between neighbouring terrain samples that counts as a step, m.
const STEP_RISE_M: f32 = 0.06;

/// How far beyond each hip line [`terrain_pitch_rad`] samples the ground, m.
const PITCH_REACH_M: f32 = 0.3;

/// Spacing of [`terrain_pitch_rad`]'s samples, m.
const PITCH_SAMPLE_M: f32 = 0.05;

/// Keeps a planned joint angle where the drive can hold it: inside the joint's limits by
/// [`LIMIT_MARGIN_RAD`], and the calf bent by at least [`LEAST_CALF_BEND_RAD`] (a straight leg is
/// singular, and a calf driven at its limit runs 0.15 rad past it at 50 Hz, `sim/core/tests/actuation.rs`,
/// where the controller's frame check rejects it).
fn within_reach(joint: usize, angle_rad: f32) -> f32 {
    let spec = &JOINTS[joint];
    let mut upper = spec.upper_rad - LIMIT_MARGIN_RAD;
    if spec.kind == JointKind::Lower {
        upper = upper.min(-LEAST_CALF_BEND_RAD);
    }
    angle_rad.clamp(spec.lower_rad + LIMIT_MARGIN_RAD, upper)
}

/// The stance feet's mean height, m (all four feet's when none is down).
fn stance_ground_m(feet_world: &[Vector; NUM_LEGS], stance_feet: &[usize]) -> f32 {
    if stance_feet.is_empty() {
        feet_world.iter().map(|p| p.z).sum::<f32>() / 4.0
    } else {
        stance_feet.iter().map(|&l| feet_world[l].z).sum::<f32>() / stance_feet.len() as f32
    }
}

/// Where stance foot `l`, now at `foot`, is held: a foot the clock has put down while it is still
/// above the ground (a late touch-down on a lower step) keeps reaching down, by at most
/// `reach_down_m`, instead of being held in the air; over its swing's `planned` touch-down where one
/// is given (the foot carries no load yet), over where it is otherwise.
fn reached_down(
    world: &SimWorld,
    l: usize,
    foot: Vector,
    planned: Option<Vector>,
    reach_down_m: f32,
) -> Vector {
    let (x, y) = planned.map_or((foot.x, foot.y), |p| (p.x, p.y));
    let ground_m = world.terrain.height_at(x, y) + foot_radius_m(world, l);
    let reach_m = (foot.z - ground_m).clamp(0.0, reach_down_m);
    Vector::new(x, y, foot.z - reach_m)
}

/// What the legs' targets of a tick are made from besides the swings' plan.
struct LegPlan<'a> {
    /// The base `lead_ticks` ahead, where loaded stance feet are held from.
    ahead: Pose,
    /// The base now.
    pose: Pose,
    /// Which feet the clock has down.
    stance: [bool; NUM_LEGS],
    /// Every foot's centre in the world, m.
    feet_world: [Vector; NUM_LEGS],
    /// The stance feet, in the order of `forces`.
    stance_feet: &'a [usize],
    /// Each stance foot's share of the body wrench, N (world frame).
    forces: &'a [[f32; 3]],
}

/// What every swing of a tick shares: the base's heading and the command, and the gait's timing.
struct SwingPlan {
    /// Base yaw, rad.
    yaw: f32,
    /// The commanded yaw rate, rad/s.
    yaw_rate_rad_s: f32,
    /// The commanded velocity in the world, m/s.
    v_cmd: Vector,
    /// A swing's duration, s.
    swing_s: f32,
    /// A stance's duration, s.
    stance_s: f32,
    /// Whether the gait is the walk (its own edge margins).
    walking: bool,
    /// Whether the ground near the body is flat ([`largest_rise_near_m`] under
    /// [`FLAT_RELIEF_M`]): a swing over flat ground may keep [`GaitParams::flat_step_height_m`].
    flat_near: bool,
}

/// How far inside its limits a planned joint angle stays, rad.
const LIMIT_MARGIN_RAD: f32 = 0.15;

/// The least calf bend a plan uses, rad (the calf's limit is -0.43).
const LEAST_CALF_BEND_RAD: f32 = 0.7;

/// One [`WalkingExpert`] per environment of a [`sim_core::env::VecEnv`], each reset when its
/// environment starts an episode (its world's tick count starts again at 0).
#[derive(Clone, Debug)]
pub struct WalkingExperts {
    experts: Vec<WalkingExpert>,
    ticks: Vec<u64>,
}

impl WalkingExperts {
    /// Fresh experts for `num_envs` environments.
    pub fn new(num_envs: usize) -> Self {
        Self::with_gait(num_envs, GaitParams::default())
    }

    /// Fresh experts for `num_envs` environments, each with the gait `gait`.
    pub fn with_gait(num_envs: usize, gait: GaitParams) -> Self {
        let expert = WalkingExpert {
            gait,
            ..WalkingExpert::default()
        };
        Self {
            experts: vec![expert; num_envs],
            ticks: vec![u64::MAX; num_envs],
        }
    }

    /// Every environment's walking teacher action (`num_envs x 12`), each from its expert under
    /// the environment's command and by its pipeline's trot clock ([`sim_core::env::VecEnv::gait_clock`]),
    /// in parallel (each expert reads only its own world, so the result does not depend on the
    /// thread count).
    ///
    /// # Panics
    /// If `env` has another number of environments.
    pub fn actions(&mut self, env: &sim_core::env::VecEnv) -> Vec<f32> {
        use rayon::prelude::*;
        assert_eq!(
            env.num_envs(),
            self.experts.len(),
            "one expert per environment"
        );
        let physics = env.config().physics;
        let tick_s = physics.dt_s * physics.substeps as f32;
        let commands = env.commands();
        self.experts
            .par_iter_mut()
            .zip(self.ticks.par_iter_mut())
            .enumerate()
            .flat_map_iter(|(i, (expert, last))| {
                let world = env.world(i);
                if world.ticks() < *last {
                    expert.reset();
                }
                *last = world.ticks();
                expert
                    .action(world, commands[i], env.gait_clock(i), tick_s)
                    .to_vec()
            })
            .collect()
    }
}

impl crate::Labeller for WalkingExperts {
    fn kind(&self) -> controller::layout::ActionKind {
        controller::layout::ActionKind::Walking
    }

    /// [`WalkingExperts::actions`].
    fn label(&mut self, env: &sim_core::env::VecEnv) -> Vec<f32> {
        self.actions(env)
    }
}

/// The highest foot-centre height over the ground on the straight line from `from` to `to` (the
/// terrain sampled every [`PATH_SAMPLE_M`], plus the foot's `radius_m`), m.
fn highest_along(world: &SimWorld, from: Vector, to: Vector, radius_m: f32) -> f32 {
    let length = ((to.x - from.x).powi(2) + (to.y - from.y).powi(2)).sqrt();
    let samples = (length / PATH_SAMPLE_M).ceil().max(1.0) as usize;
    (0..=samples)
        .map(|k| {
            let p = from + (to - from) * (k as f32 / samples as f32);
            world.terrain.height_at(p.x, p.y) + radius_m
        })
        .fold(f32::NEG_INFINITY, f32::max)
}

/// The most the ground rises between neighbouring samples near the body, and along a swing above
/// the lower of its lift-off and touch-down, for the swing to count as over flat ground
/// ([`GaitParams::flat_step_height_m`]), m.
const FLAT_RELIEF_M: f32 = 0.02;

/// Spacing of the terrain samples along a swing, m (a fraction of the 0.45 m box cell and of the
/// 0.3 m stair step).
const PATH_SAMPLE_M: f32 = 0.05;

/// Radius of foot `l`'s ball collider, m (its centre stands this high over the ground).
fn foot_radius_m(world: &SimWorld, l: usize) -> f32 {
    world
        .physics
        .colliders
        .get(world.robot.feet[l])
        .and_then(|c| c.shape().as_ball().map(|b| b.radius))
        .unwrap_or(0.0)
}
