/// A single link of inertia `i` about a vertical revolute joint on a fixed body, no gravity: the
/// PD drive's step response against `theta'' = (kp (target - theta) - kd theta') / i`; returns the largest
/// error over 1 s as a fraction of the step. Needs `common/one_link_rig.rs` included before it.
fn pd_step_error(cfg: PhysicsConfig, i_kgm2: f32, kp: f32, kd: f32) -> f32 {
    let target = 0.5;
    let mut rig = Rig::with_gains(cfg, i_kgm2, target, None, kp, kd);
    let (zeta, wn) = (kd / (2.0 * (kp * i_kgm2).sqrt()), (kp / i_kgm2).sqrt());
    let wd = wn * (1.0 - zeta * zeta).sqrt();
    let mut worst = 0.0f32;
    let steps = (1.0 / cfg.dt_s) as usize;
    for n in 1..=steps {
        rig.world.step();
        let theta = rig.angle_rad();
        let t = n as f32 * cfg.dt_s;
        let analytic = target
            * (1.0 - (-zeta * wn * t).exp() * ((wd * t).cos() + zeta * wn / wd * (wd * t).sin()));
        worst = worst.max((theta - analytic).abs());
    }
    worst / target
}
