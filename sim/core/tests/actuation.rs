//! The actuation as rapier applies it, measured at each physics setting (sim/README.md,
//! "Actuation as rapier applies it"): the effective stiffness of the PD drive under a static load,
//! the effective damping and frequency of its step response, and how far a fast joint runs past its limit. One
//! link on a revolute multibody joint, the robot's drive model (`MotorModel::ForceBased`, kp 500,
//! kd 5: REFERENCE 1.5), no gravity, at `PhysicsConfig::compared()`: one 20 ms step per tick with 1 solver
//! iteration, the default (four 5 ms steps with 1 iteration), and the reference's 200 Hz with 4.
//! The printed table is in sim/README.md ("Actuation").

use rapier3d::math::Vector;
use rapier3d::prelude::*;
use sim_core::world::PhysicsConfig;

// `Rig`: one PD-driven link on a fixed base, and the drive gains.
include!("common/one_link_rig.rs");

/// Stiffness under a static load: the deflection after 3 s under `torque_nm`, as `torque / deflection`.
fn static_stiffness(cfg: PhysicsConfig, i_kgm2: f32, torque_nm: f32) -> f32 {
    let mut rig = Rig::new(cfg, i_kgm2, 0.0, None);
    let ticks = (3.0 / rig.tick_s()) as usize;
    for _ in 0..ticks {
        rig.tick(torque_nm);
    }
    assert!(rig.rate_rad_s().abs() < 1e-3, "not settled");
    torque_nm / rig.angle_rad()
}

/// The step response to a 0.2 rad target from rest, sampled every tick: the first overshoot's
/// damping ratio (`-ln(os) / sqrt(pi^2 + ln(os)^2)`) and the frequency from the first peak's time.
fn step_response(cfg: PhysicsConfig, i_kgm2: f32) -> (f32, f32) {
    let step = 0.2;
    let mut rig = Rig::new(cfg, i_kgm2, step, None);
    let (mut peak, mut peak_t) = (0.0f32, 0.0f32);
    let ticks = (1.5 / rig.tick_s()) as usize;
    for k in 1..=ticks {
        rig.tick(0.0);
        let q = rig.angle_rad();
        if q > peak {
            peak = q;
            peak_t = k as f32 * rig.tick_s();
        }
    }
    let overshoot = (peak - step) / step;
    let zeta = if overshoot > 1e-4 {
        let l = overshoot.ln();
        -l / (core::f32::consts::PI.powi(2) + l * l).sqrt()
    } else {
        1.0 // no overshoot seen: at least critically damped
    };
    // Peak time t_p = pi / omega_d, omega_n = omega_d / sqrt(1 - zeta^2).
    let omega_n = core::f32::consts::PI / peak_t / (1.0 - zeta * zeta).max(1e-6).sqrt();
    (zeta, omega_n)
}

/// How far a link driven by the PD towards a target `0.5` rad past its limit (as a kicked calf's
/// is) from `0.3` rad before it gets past the limit, rad: read after every physics step.
fn pushed_limit_overshoot(cfg: PhysicsConfig, i_kgm2: f32) -> f32 {
    let limit = 0.3;
    let mut rig = Rig::new(cfg, i_kgm2, limit + 0.5, Some([-1.0, limit]));
    let mut deepest = f32::NEG_INFINITY;
    for _ in 0..(1.0 / rig.tick_s()) as usize {
        for _ in 0..cfg.substeps {
            rig.world.step();
            deepest = deepest.max(rig.angle_rad() - limit);
        }
    }
    deepest
}

/// How far a free link coasting at `rate_rad_s` into its limit gets past it, rad, read after every
/// physics step and after every tick.
fn limit_overshoot(cfg: PhysicsConfig, i_kgm2: f32, rate_rad_s: f32) -> (f32, f32) {
    let limit = 0.3;
    let mut rig = Rig::with_gains(cfg, i_kgm2, 0.0, Some([-1.0, limit]), 0.0, 0.0);
    // One physics step of torque `I rate / dt` sets the rate; the link then coasts.
    let kick = i_kgm2 * rate_rad_s / cfg.dt_s;
    let (mut any_step, mut at_tick) = (f32::NEG_INFINITY, f32::NEG_INFINITY);
    let mut first = true;
    for _ in 0..(1.0 / rig.tick_s()) as usize {
        for _ in 0..cfg.substeps {
            let b = &mut rig.world.bodies[rig.link];
            b.reset_torques(false);
            if std::mem::take(&mut first) {
                b.add_torque(Vector::new(0.0, 0.0, kick), true);
            }
            rig.world.step();
            any_step = any_step.max(rig.angle_rad() - limit);
        }
        at_tick = at_tick.max(rig.angle_rad() - limit);
    }
    (any_step, at_tick)
}

#[test]
fn the_drive_holds_its_nominal_stiffness_under_a_static_load_at_every_setting() {
    for (name, cfg) in PhysicsConfig::compared() {
        // A calf-like link carrying 60 N m (a front foot's share of the load at the knee lever).
        let k = static_stiffness(cfg, 0.1, 60.0);
        println!("{name}: static stiffness {k:.1} N m/rad (kp {KP})");
        assert!((k - KP).abs() < 0.02 * KP, "{name}: {k}");
    }
}

#[test]
fn the_drives_step_response_is_damped_more_at_the_long_step() {
    // Nominal: zeta = kd / (2 sqrt(kp I)), omega_n = sqrt(kp / I).
    let mut rows = Vec::new();
    for i in [0.05f32, 0.5] {
        let (zeta_n, omega_n) = (KD / (2.0 * (KP * i).sqrt()), (KP / i).sqrt());
        for (name, cfg) in PhysicsConfig::compared() {
            let (zeta, omega) = step_response(cfg, i);
            println!(
                "I {i} kg m^2, {name}: damping ratio {zeta:.3} (nominal {zeta_n:.3}), natural frequency {omega:.1} rad/s (nominal {omega_n:.1})"
            );
            rows.push((i, name, zeta, zeta_n, omega, omega_n));
        }
    }
    for &(i, name, zeta, zeta_n, omega, omega_n) in &rows {
        if !name.starts_with("20 ms") {
            // 5 ms steps: omega dt <= 0.5 for these links; the drive is near the nominal PD, closest
            // with the reference's 4 solver iterations (measured: +0.02 to +0.06 in zeta; with 1
            // iteration +0.08 to +0.16).
            let tolerance = if name.starts_with("200 Hz") {
                0.08
            } else {
                0.2
            };
            assert!(
                (zeta - zeta_n).abs() < tolerance,
                "I {i}, {name}: zeta {zeta}"
            );
            assert!(
                (omega - omega_n).abs() < 0.1 * omega_n,
                "I {i}, {name}: {omega}"
            );
        } else {
            // The implicit 20 ms step adds damping: never less damped than nominal.
            assert!(zeta > zeta_n, "I {i}, {name}: zeta {zeta}");
        }
    }
}

#[test]
fn a_fast_joint_runs_past_its_limit_by_about_a_steps_travel() {
    for (name, cfg) in PhysicsConfig::compared() {
        for rate in [5.0f32, 20.0] {
            let (past, at_tick) = limit_overshoot(cfg, 0.05, rate);
            let per_step = rate * cfg.dt_s;
            println!(
                "{name}: at {rate} rad/s the link gets {past:.3} rad past its limit ({at_tick:.3} at a tick's end; one physics step's travel {per_step:.3})"
            );
            // rapier's multibody limit acts only once the joint is past it: the joint crosses it by
            // up to a physics step's travel, and the limit row pushes it back over the next steps.
            assert!(past >= 0.0, "{name} at {rate}: {past}");
            assert!(past <= 1.1 * per_step, "{name} at {rate}: {past}");
        }
        let pushed = pushed_limit_overshoot(cfg, 0.05);
        println!(
            "{name}: driven by kp {KP} at a target 0.5 rad past the limit: {pushed:.3} rad past it"
        );
        assert!(pushed > 0.0 && pushed < 0.5, "{name}: {pushed}");
    }
}
