// One link of a given inertia on a revolute multibody joint, driven by the robot's drive model
// (`MotorModel::ForceBased`), for the actuation and physics tests; `include!`d, so the including file
// brings `rapier3d::prelude::*`, `rapier3d::math::Vector` and `sim_core::world::PhysicsConfig`.

/// The robot's drive gains (REFERENCE 1.5).
const KP: f32 = 500.0;
const KD: f32 = 5.0;

/// One link on a revolute multibody joint about z, on a fixed base, without gravity.
struct Rig {
    world: PhysicsWorld,
    link: RigidBodyHandle,
    joint: MultibodyJointHandle,
    cfg: PhysicsConfig,
}

// Each test file that includes the rig uses a part of it.
#[allow(dead_code)]
impl Rig {
    /// A link of inertia `i_kgm2` about z on a fixed base, driven to `target_rad`, with optional
    /// limits.
    fn new(cfg: PhysicsConfig, i_kgm2: f32, target_rad: f32, limits: Option<[f32; 2]>) -> Self {
        Self::with_gains(cfg, i_kgm2, target_rad, limits, KP, KD)
    }

    /// [`Rig::new`] with other drive gains (0 and 0: a free joint).
    fn with_gains(
        cfg: PhysicsConfig,
        i_kgm2: f32,
        target_rad: f32,
        limits: Option<[f32; 2]>,
        kp: f32,
        kd: f32,
    ) -> Self {
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::ZERO;
        cfg.configure(&mut world);
        let base = world.bodies.insert(RigidBodyBuilder::fixed());
        let link = world.bodies.insert(
            RigidBodyBuilder::dynamic()
                .additional_mass_properties(MassProperties::new(
                    Vector::ZERO,
                    1.0,
                    Vector::new(i_kgm2, i_kgm2, i_kgm2),
                ))
                .can_sleep(false),
        );
        let mut joint = RevoluteJointBuilder::new(Vector::Z)
            .motor_model(MotorModel::ForceBased)
            .motor_position(target_rad, kp, kd)
            // Zero gains alone leave rapier's motor row stiff; a free joint has no motor force.
            .motor_max_force(if kp == 0.0 && kd == 0.0 { 0.0 } else { 1e6 });
        if let Some(l) = limits {
            joint = joint.limits(l);
        }
        let joint = world
            .multibody_joints
            .insert(base, link, joint, true)
            .unwrap();
        Self {
            world,
            link,
            joint,
            cfg,
        }
    }

    fn angle_rad(&self) -> f32 {
        let (mb, l) = self.world.multibody_joints.get(self.joint).unwrap();
        mb.link(l).unwrap().joint().coords()[3]
    }

    fn rate_rad_s(&self) -> f32 {
        let (mb, l) = self.world.multibody_joints.get(self.joint).unwrap();
        mb.joint_velocity(mb.link(l).unwrap())[0]
    }

    /// One control tick (the setting's physics steps) under an external torque about z.
    fn tick(&mut self, torque_nm: f32) {
        for _ in 0..self.cfg.substeps {
            let b = &mut self.world.bodies[self.link];
            b.reset_torques(false);
            b.add_torque(Vector::new(0.0, 0.0, torque_nm), true);
            self.world.step();
        }
    }

    fn tick_s(&self) -> f32 {
        self.cfg.dt_s * self.cfg.substeps as f32
    }
}
