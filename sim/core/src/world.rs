//! One simulated world: physics, the robot, the terrain, and one control tick of stepping.

use controller::frame::ActuatorFrame;
use controller::layout::{NUM_JOINTS, NUM_LEGS};
use rapier3d::math::{Pose, Vector};
use rapier3d::prelude::*;

use crate::robot::{
    JointFault, MassRandomisation, RobotHandles, RobotModel, apply_motors, build_robot,
    joint_state, set_robot_state,
};
use crate::seat::SeatAccelerometer;
use crate::terrain::Terrain;

/// Standard gravity, m/s^2.
pub const GRAVITY_M_S2: f32 = 9.81;

/// Physics settings. The control tick is `dt_s * substeps` and must be 20 ms (50 Hz policy).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PhysicsConfig {
    /// Physics step, s. Default 0.005, four per tick (the reference's step, REFERENCE 5.1).
    pub dt_s: f32,
    /// Physics steps per control tick. Default 4.
    pub substeps: u32,
    /// rapier `num_solver_iterations` (solver substeps). Default 1.
    pub solver_iterations: usize,
    /// rapier `num_internal_pgs_iterations`. Default 8.
    pub pgs_iterations: usize,
    /// rapier `num_internal_stabilization_iterations`. Default 0.
    pub stabilization_iterations: usize,
    /// Build the steering (`upper2`) and wheel joints as fixed joints: the walking-only robot, 18
    /// degrees of freedom (6 of the base and 12 leg joints) instead of 26. In walking the steering
    /// is held at 0 and the wheels are braked, so a walking teacher may train on it; the mass matrix
    /// rapier rebuilds every step then has about half the entries. Those joints then read 0 and
    /// take no command. Default false: evaluation, the course and every transformation use the
    /// full robot.
    pub locked_wheel_joints: bool,
}

impl PhysicsConfig {
    /// Four 5 ms physics steps per tick with rapier's one solver iteration (8 internal PGS
    /// iterations, no stabilisation pass): the default. It has the step of
    /// [`PhysicsConfig::REFERENCE_200HZ`] at a quarter of its mass-matrix rebuilds, chosen by
    /// measurement over [`PhysicsConfig::ONE_STEP_20MS`] (`docs/design.md`, "Physics setting").
    pub const STEPS_200HZ_ONE_ITERATION: PhysicsConfig = PhysicsConfig {
        dt_s: 0.005,
        substeps: 4,
        solver_iterations: 1,
        pgs_iterations: 8,
        stabilization_iterations: 0,
        locked_wheel_joints: false,
    };

    /// One 20 ms physics step per control tick, one solver iteration with 8 internal PGS iterations,
    /// no stabilisation pass: the default before [`PhysicsConfig::STEPS_200HZ_ONE_ITERATION`], kept
    /// for comparisons. Cheaper (one mass-matrix rebuild per tick), but its implicit drive damps the
    /// joints beyond their nominal kd (`docs/design.md`, "Physics setting").
    pub const ONE_STEP_20MS: PhysicsConfig = PhysicsConfig {
        dt_s: 0.02,
        substeps: 1,
        solver_iterations: 1,
        pgs_iterations: 8,
        stabilization_iterations: 0,
        locked_wheel_joints: false,
    };

    /// The settings the actuation measurements and the second-simulator check compare, by name:
    /// [`PhysicsConfig::ONE_STEP_20MS`], the default and the reference's 200 Hz.
    pub fn compared() -> [(&'static str, PhysicsConfig); 3] {
        [
            ("20 ms x 1, 1 it", PhysicsConfig::ONE_STEP_20MS),
            ("default 5 ms x 4, 1 it", PhysicsConfig::default()),
            ("200 Hz (5 ms x 4, 4 it)", PhysicsConfig::REFERENCE_200HZ),
        ]
    }

    /// Writes the step length and the solver settings into `world`'s integration parameters.
    pub fn configure(&self, world: &mut PhysicsWorld) {
        let p = &mut world.integration_parameters;
        p.dt = self.dt_s;
        p.num_solver_iterations = self.solver_iterations;
        p.num_internal_pgs_iterations = self.pgs_iterations;
        p.num_internal_stabilization_iterations = self.stabilization_iterations;
    }

    /// The reference's 200 Hz physics with rapier's default solver (four solver iterations per
    /// physics step; `docs/design.md`, "Physics setting").
    pub const REFERENCE_200HZ: PhysicsConfig = PhysicsConfig {
        dt_s: 0.005,
        substeps: 4,
        solver_iterations: 4,
        pgs_iterations: 1,
        stabilization_iterations: 1,
        locked_wheel_joints: false,
    };
}

impl Default for PhysicsConfig {
    /// [`PhysicsConfig::STEPS_200HZ_ONE_ITERATION`].
    fn default() -> Self {
        Self::STEPS_200HZ_ONE_ITERATION
    }
}

/// A force and torque on the passenger, world frame, held until changed (REFERENCE 6).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Disturbance {
    /// Force at the passenger's centre of mass, N.
    pub force_n: Vector,
    /// Torque, N m.
    pub torque_nm: Vector,
}

/// Contact normal forces measured over the last tick, N (mean over its physics steps).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ContactForces {
    /// Per foot.
    pub feet_n: [f32; NUM_LEGS],
    /// Per knee wheel.
    pub wheels_n: [f32; NUM_LEGS],
    /// Largest force on any base, chair, passenger or thigh collider.
    pub body_max_n: f32,
    /// Largest force on any thigh.
    pub thigh_max_n: f32,
}

/// The robot in its world. Serialisable (postcard): a restored world steps on bit for bit as the
/// original would have (`sim/core/tests/snapshot.rs`), which is what an exact training resume needs.
#[derive(serde::Serialize, serde::Deserialize)]
pub struct SimWorld {
    /// rapier's world; public for inspection.
    pub physics: PhysicsWorld,
    /// Handles of the robot.
    pub robot: RobotHandles,
    /// The terrain.
    pub terrain: Terrain,
    config: PhysicsConfig,
    command: Option<ActuatorFrame>,
    /// Drive failures per joint (fault injection: a joint losing torque, a jammed joint).
    pub joint_faults: [JointFault; NUM_JOINTS],
    /// Disturbance on the passenger.
    pub disturbance: Disturbance,
    passenger_com_base: Vector,
    ticks: u64,
    prev_base_velocity: Vector,
    base_acceleration: Vector,
    contacts: ContactForces,
    drive_torque_nm: [f32; NUM_JOINTS],
    /// A seat accelerometer sampled at every physics step while set (`None` by default: the
    /// training never reads it). Not serialised: a restored world starts it afresh.
    #[serde(skip)]
    pub seat: Option<SeatAccelerometer>,
}

impl SimWorld {
    /// Builds the world: terrain, then the robot with its base at `base_pose` and joints at `q`.
    pub fn new(
        model: &RobotModel,
        terrain: Terrain,
        base_pose: Pose,
        q: &[f32; NUM_JOINTS],
        masses: MassRandomisation,
        config: PhysicsConfig,
    ) -> Self {
        let mut physics = PhysicsWorld::new();
        physics.gravity = Vector::new(0.0, 0.0, -GRAVITY_M_S2);
        config.configure(&mut physics);
        terrain.insert(&mut physics);
        let robot = build_robot(
            &mut physics,
            model,
            base_pose,
            masses,
            config.locked_wheel_joints,
        );
        set_robot_state(&mut physics, &robot, base_pose, q);
        let passenger_com_base = model.passenger.local_com;
        Self {
            physics,
            robot,
            terrain,
            config,
            command: None,
            joint_faults: [JointFault::Healthy; NUM_JOINTS],
            disturbance: Disturbance::default(),
            passenger_com_base,
            ticks: 0,
            prev_base_velocity: Vector::ZERO,
            base_acceleration: Vector::ZERO,
            contacts: ContactForces::default(),
            drive_torque_nm: [0.0; NUM_JOINTS],
            seat: None,
        }
    }

    /// The physics settings.
    pub fn config(&self) -> &PhysicsConfig {
        &self.config
    }

    /// Length of a control tick in whole microseconds.
    pub fn tick_us(&self) -> u64 {
        (f64::from(self.config.dt_s) * f64::from(self.config.substeps) * 1e6).round() as u64
    }

    /// Simulated time, s (an exact count of ticks times the tick).
    pub fn time_s(&self) -> f64 {
        (self.ticks * self.tick_us()) as f64 * 1e-6
    }

    /// Control ticks simulated.
    pub fn ticks(&self) -> u64 {
        self.ticks
    }

    /// Sets the actuator command used from the next tick on.
    pub fn set_command(&mut self, cmd: ActuatorFrame) {
        self.command = Some(cmd);
    }

    /// Makes the ground slippery: every collider that is not the robot's gets the friction
    /// coefficient that, combined with the robot's ([`crate::robot::ROBOT_FRICTION`], by
    /// multiplication), gives `friction` at the robot's contacts.
    pub fn set_ground_friction(&mut self, friction: f32) {
        let robot: std::collections::HashSet<ColliderHandle> =
            self.robot.colliders.iter().map(|(h, _)| *h).collect();
        for (h, c) in self.physics.colliders.iter_mut() {
            if !robot.contains(&h) {
                c.set_friction(friction / crate::robot::ROBOT_FRICTION);
            }
        }
    }

    /// Sets the friction that leg `leg`'s wheel meets on ground of the terrain's default friction
    /// (1.0) to `friction`, the rest unchanged (a wheel on a slippery patch; rapier multiplies the
    /// two colliders' coefficients).
    pub fn set_wheel_friction(&mut self, leg: usize, friction: f32) {
        if let Some(c) = self
            .robot
            .wheels
            .get(leg)
            .and_then(|&h| self.physics.colliders.get_mut(h))
        {
            c.set_friction(friction);
        }
    }

    /// Tilts gravity by `angle_rad` about the world axis `axis` (unit), keeping its magnitude: on flat
    /// ground this stands in for a uniform slope of `tan(angle_rad)` (the tipping test ramps it). The
    /// simulated IMU does not follow; use it without a controller in the loop.
    pub fn tilt_gravity(&mut self, axis: Vector, angle_rad: f32) {
        let down = Vector::new(0.0, 0.0, -GRAVITY_M_S2);
        self.physics.gravity = rapier3d::math::Rotation::from_axis_angle(axis, angle_rad) * down;
    }

    /// Moves the robot to `base_pose` with joints `q`, at rest.
    pub fn reset_robot(&mut self, base_pose: Pose, q: &[f32; NUM_JOINTS]) {
        set_robot_state(&mut self.physics, &self.robot, base_pose, q);
        self.prev_base_velocity = Vector::ZERO;
        self.base_acceleration = Vector::ZERO;
        self.command = None;
        self.drive_torque_nm = [0.0; NUM_JOINTS];
        if let Some(seat) = self.seat.as_mut() {
            seat.restart();
        }
    }

    /// The base body's pose (the base link frame).
    pub fn base_pose(&self) -> Pose {
        *self.physics.bodies[self.robot.base].position()
    }

    /// World velocity of the base frame's origin (not of the loaded base's centre of mass), m/s.
    pub fn base_velocity(&self) -> Vector {
        let rb = &self.physics.bodies[self.robot.base];
        rb.velocity_at_point(rb.position().translation)
    }

    /// World angular velocity of the base, rad/s.
    pub fn base_angular_velocity(&self) -> Vector {
        self.physics.bodies[self.robot.base].angvel()
    }

    /// World acceleration of the base frame's origin over the last tick, m/s^2.
    pub fn base_acceleration(&self) -> Vector {
        self.base_acceleration
    }

    /// World position of the passenger's centre of mass, m.
    pub fn passenger_position(&self) -> Vector {
        self.base_pose().transform_point(self.passenger_com_base)
    }

    /// Joint angles and rates.
    pub fn joint_state(&self) -> ([f32; NUM_JOINTS], [f32; NUM_JOINTS]) {
        joint_state(&self.physics, &self.robot)
    }

    /// Contact forces over the last tick.
    pub fn contacts(&self) -> &ContactForces {
        &self.contacts
    }

    /// The torque each drive applied over the last tick (its current sensor's reading), N m: the
    /// mean over the tick's physics steps of what `apply_motors` returns; zero before a command.
    pub fn drive_torques_nm(&self) -> &[f32; NUM_JOINTS] {
        &self.drive_torque_nm
    }

    /// Whether any body has left the finite numbers (rapier quarantines such bodies).
    pub fn is_finite(&self) -> bool {
        self.physics.quarantine().is_empty() && self.base_pose().is_finite()
    }

    /// One control tick: `substeps` physics steps with the motors re-limited and the disturbance
    /// re-applied before each, contact forces averaged over them.
    pub fn step_tick(&mut self) {
        let mut sum = ContactForces::default();
        let mut torque_sum_nm = [0.0f32; NUM_JOINTS];
        let dt = self.config.dt_s;
        for _ in 0..self.config.substeps {
            if let Some(cmd) = &self.command {
                let torque_nm =
                    apply_motors(&mut self.physics, &self.robot, cmd, &self.joint_faults);
                for (sum, t) in torque_sum_nm.iter_mut().zip(torque_nm) {
                    *sum += t;
                }
            }
            let point = self.passenger_position();
            let base = &mut self.physics.bodies[self.robot.base];
            base.reset_forces(false);
            base.reset_torques(false);
            base.add_force_at_point(self.disturbance.force_n, point, true);
            base.add_torque(self.disturbance.torque_nm, true);
            self.physics.step();
            if let Some(seat) = self.seat.as_mut() {
                seat.sample(
                    &self.physics.bodies[self.robot.base],
                    self.physics.gravity,
                    dt,
                );
            }
            let c = self.read_contacts(dt);
            for l in 0..NUM_LEGS {
                sum.feet_n[l] += c.feet_n[l];
                sum.wheels_n[l] += c.wheels_n[l];
            }
            sum.body_max_n = sum.body_max_n.max(c.body_max_n);
            sum.thigh_max_n = sum.thigh_max_n.max(c.thigh_max_n);
        }
        let n = self.config.substeps as f32;
        for l in 0..NUM_LEGS {
            sum.feet_n[l] /= n;
            sum.wheels_n[l] /= n;
        }
        self.contacts = sum;
        self.drive_torque_nm = torque_sum_nm.map(|t| t / n);
        let v = self.base_velocity();
        self.base_acceleration = (v - self.prev_base_velocity) / (dt * n);
        self.prev_base_velocity = v;
        self.ticks += 1;
    }

    fn normal_force(&self, collider: ColliderHandle, dt: f32) -> f32 {
        self.physics
            .narrow_phase
            .contact_pairs_with(collider)
            .map(|p| p.total_impulse_magnitude())
            .sum::<f32>()
            / dt
    }

    fn read_contacts(&self, dt: f32) -> ContactForces {
        let mut c = ContactForces::default();
        for l in 0..NUM_LEGS {
            c.feet_n[l] = self.normal_force(self.robot.feet[l], dt);
            c.wheels_n[l] = self.normal_force(self.robot.wheels[l], dt);
        }
        for (h, role) in &self.robot.colliders {
            use crate::robot::ColliderRole::*;
            match role {
                Base | Chair | Passenger => {
                    c.body_max_n = c.body_max_n.max(self.normal_force(*h, dt))
                }
                Thigh(_) => {
                    let f = self.normal_force(*h, dt);
                    c.thigh_max_n = c.thigh_max_n.max(f);
                    c.body_max_n = c.body_max_n.max(f);
                }
                Foot(_) | Wheel(_) => {}
            }
        }
        c
    }
}
