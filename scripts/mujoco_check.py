#!/usr/bin/env python3
"""A second simulator as a check on rapier (sim/README.md, "A second simulator as a check"; not part of the build or the tests).

Loads fixtures/quadruped_wheelchair.urdf in MuJoCo with a floating base, the same PD drives (position
actuators with the layout's kp and kd, the wheels as velocity servos, effort limits, the wheel rotors as
armature) and a ground plane, runs the three measurements of `sim/examples/cross_check.rs` (the walking
stance after 5 s, a 5 cm drop, a 0.2 rad step of the front-left calf without gravity) at MuJoCo's 5 ms and
1 ms steps, and prints them beside rapier's at each physics setting.

    pip install mujoco
    cargo run --release -p sim --example cross_check > rapier.json
    python3 scripts/mujoco_check.py rapier.json

The drive table (posture, gains, limits, armature) comes from the Rust side's JSON, so the two use the
same numbers. Collision shapes are the URDF's (rapier replaces the wheel cylinders by balls); every robot
geometry collides with the ground only, as in rapier.
"""
import json
import sys

import mujoco
import numpy as np

FRICTION = 0.8  # sim_core::robot::ROBOT_FRICTION (terrain 1.0, multiplied)


def build(info, timestep, gravity=True, base_z=1.0):
    spec = mujoco.MjSpec.from_file(info["urdf"])
    spec.option.timestep = timestep
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    if not gravity:
        spec.option.gravity = [0, 0, 0]
    base = spec.body("base")
    base.add_freejoint()
    base.pos = [0, 0, base_z]
    for g in spec.geoms:
        g.contype, g.conaffinity = 1, 2
        g.friction = [FRICTION, 0.005, 0.0001]
    spec.worldbody.add_geom(
        type=mujoco.mjtGeom.mjGEOM_PLANE, size=[20, 20, 0.1], contype=2, conaffinity=1,
        friction=[1.0, 0.005, 0.0001])
    for j in info["joints"]:
        joint = spec.joint(j["name"])
        joint.armature = j["armature_kgm2"]
        act = spec.add_actuator(name=j["name"], target=j["name"],
                                trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.gaintype = mujoco.mjtGain.mjGAIN_FIXED
        act.biastype = mujoco.mjtBias.mjBIAS_AFFINE
        act.forcelimited = True
        act.forcerange = [-j["effort_nm"], j["effort_nm"]]
        if j["wheel"]:
            # Velocity servo at rest: force = kd (0 - qd).
            act.gainprm[0] = j["kd_nm_s_rad"]
            act.biasprm[:3] = [0, 0, -j["kd_nm_s_rad"]]
        else:
            # Position servo: force = kp (target - q) - kd qd.
            act.gainprm[0] = j["kp_nm_rad"]
            act.biasprm[:3] = [0, -j["kp_nm_rad"], -j["kd_nm_s_rad"]]
    model = spec.compile()
    data = mujoco.MjData(model)
    return model, data


def set_posture(info, model, data):
    for j in info["joints"]:
        adr = model.joint(j["name"]).qposadr[0]
        data.qpos[adr] = j["posture_rad"]
        data.ctrl[model.actuator(j["name"]).id] = 0.0 if j["wheel"] else j["posture_rad"]
    mujoco.mj_forward(model, data)


def lowest_point(model, data):
    """Height of the lowest robot geometry above the ground (its lowest extent, from the AABB)."""
    z = np.inf
    for g in range(model.ngeom):
        if model.geom_contype[g] != 1:
            continue
        z = min(z, data.geom_xpos[g][2] - model.geom_rbound[g])
    return z


def placed(info, timestep, gravity=True, lift=0.0):
    model, data = build(info, timestep, gravity)
    set_posture(info, model, data)
    if gravity:
        # Lower the robot onto the ground (feet touching), then lift it by `lift`.
        data.qpos[2] -= lowest_point(model, data) - lift
        mujoco.mj_forward(model, data)
    return model, data


def run(model, data, seconds, each=None):
    for _ in range(int(round(seconds / model.opt.timestep))):
        mujoco.mj_step(model, data)
        if each:
            each()


def stand(info, timestep):
    model, data = placed(info, timestep)
    x0, z0 = data.qpos[:2].copy(), data.qpos[2]
    run(model, data, 5.0)
    calf = next(j for j in info["joints"] if j["name"] == "FL_lower")
    q = data.qpos[model.joint("FL_lower").qposadr[0]]
    return {"start_base_z_m": z0, "base_z_m": data.qpos[2],
            "calf_sag_rad": calf["posture_rad"] - q,
            "drift_m": float(np.linalg.norm(data.qpos[:2] - x0))}


def drop(info, timestep):
    model, data = placed(info, timestep, lift=0.05)
    z0, lowest = data.qpos[2], [np.inf]
    run(model, data, 3.0, lambda: lowest.__setitem__(0, min(lowest[0], data.qpos[2])))
    return {"start_base_z_m": z0, "lowest_base_z_m": lowest[0], "final_base_z_m": data.qpos[2]}


def calf_step(info, timestep):
    model, data = placed(info, timestep, gravity=False)
    adr = model.joint("FL_lower").qposadr[0]
    start, step = data.qpos[adr], 0.2
    data.ctrl[model.actuator("FL_lower").id] = start + step
    peak = [-np.inf, 0.0]

    def watch():
        now = data.qpos[adr] - start
        if now > peak[0]:
            peak[0], peak[1] = now, data.time
    run(model, data, 1.0, watch)
    return {"step_rad": step, "overshoot": (peak[0] - step) / step, "peak_time_s": peak[1]}


def row(name, r):
    s, d, c = r["stand"], r["drop"], r["calf_step"]
    return (f"| {name} | {s['base_z_m']:.3f} | {s['start_base_z_m'] - s['base_z_m']:.3f} | "
            f"{s['calf_sag_rad']:.3f} | {100 * s['drift_m']:.1f} | "
            f"{d['start_base_z_m'] - d['lowest_base_z_m']:.3f} | {d['final_base_z_m']:.3f} | "
            f"{100 * c['overshoot']:.1f} | {1000 * c['peak_time_s']:.0f} |")


def main():
    info = json.load(open(sys.argv[1] if len(sys.argv) > 1 else "rapier.json"))
    print(f"mujoco {mujoco.__version__}; robot {info['total_mass_kg']:.1f} kg")
    print("| simulator, setting | stance base z m | sag from the touch-down pose m | FL calf sag rad | "
          "drift cm | drop: deepest below the start m | drop: base z after 3 s m | "
          "calf step overshoot % | calf step peak time ms |")
    print("|---|---|---|---|---|---|---|---|---|")
    for name, r in info["rapier"].items():
        print(row(f"rapier, {name}", r))
    for timestep in (0.005, 0.001):
        r = {"stand": stand(info, timestep), "drop": drop(info, timestep),
             "calf_step": calf_step(info, timestep)}
        print(row(f"MuJoCo, {1000 * timestep:.0f} ms implicitfast", r))


if __name__ == "__main__":
    main()
