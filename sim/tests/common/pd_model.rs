/// A single link of inertia `i` about a vertical revolute joint on a fixed body, no gravity: the
/// PD drive's step response against `theta'' = (kp (target - theta) - kd theta') / i`; returns the largest
/// error over 1 s as a fraction of the step.
fn pd_step_error(cfg: PhysicsConfig, i_kgm2: f32, kp: f32, kd: f32) -> f32 {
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
    let target = 0.5;
    let joint = RevoluteJointBuilder::new(Vector::Z)
        .motor_model(MotorModel::ForceBased)
        .motor_position(target, kp, kd)
        .motor_max_force(1e6);
    let h = world
        .multibody_joints
        .insert(base, link, joint, true)
        .unwrap();
    let (zeta, wn) = (kd / (2.0 * (kp * i_kgm2).sqrt()), (kp / i_kgm2).sqrt());
    let wd = wn * (1.0 - zeta * zeta).sqrt();
    let mut worst = 0.0f32;
    let steps = (1.0 / cfg.dt_s) as usize;
    for n in 1..=steps {
        world.step();
        let (mb, l) = world.multibody_joints.get(h).unwrap();
        let theta = mb.link(l).unwrap().joint().coords()[3];
        let t = n as f32 * cfg.dt_s;
        let analytic = target
            * (1.0 - (-zeta * wn * t).exp() * ((wd * t).cos() + zeta * wn / wd * (wd * t).sin()));
        worst = worst.max((theta - analytic).abs());
    }
    worst / target
}
