#!/usr/bin/env python3
"""Reference numbers for the MJCF reader from MuJoCo itself: dm_control's CMU humanoid as
MuJoCo compiles it. The output is crates/motion/tests/fixtures/humanoid_cmu_mujoco.json.

What it records, at MuJoCo's reference configuration (qpos0, forward kinematics only):
for every body but the world, its name, parent, mass (MuJoCo's, from the geoms' density),
world position and quaternion (w, x, y, z); for every joint, its name, type, body, world
axis, world anchor and range in radians (MuJoCo converts the file's degrees); for every
geom, its name, body, type and world centre. Then, under "posed", a second configuration
(every hinge at a fixed angle inside its range, listed by name) and every body's world
position and quaternion there: it tells whether several hinges in one body compose in
MuJoCo's order. The Rust test
(crates/motion/tests/import_mjcf.rs) reads the same file with motion::import::mjcf and
composes the frames itself; the numbers here come from MuJoCo's compiler, not from ours.

How to run (MuJoCo from PyPI; scripts/bench-peers.sh makes the same venv):
    python3 -m venv .cache/peers-venv && .cache/peers-venv/bin/pip install mujoco==4.0.1 numpy
    scripts/setup-characters.sh
    .cache/peers-venv/bin/python scripts/gen_mjcf_reference.py
"""
import json
import math
import os
import sys

import mujoco

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
MODEL = os.path.join(ROOT, "data/characters/imported/dm_control/suite/humanoid_CMU.xml")
OUT = os.path.join(ROOT, "crates/motion/tests/fixtures/humanoid_cmu_mujoco.json")
TYPES = {mujoco.mjtJoint.mjJNT_FREE: "free", mujoco.mjtJoint.mjJNT_BALL: "ball",
         mujoco.mjtJoint.mjJNT_HINGE: "hinge", mujoco.mjtJoint.mjJNT_SLIDE: "slide"}


def main():
    m = mujoco.MjModel.from_xml_path(MODEL)
    d = mujoco.MjData(m)
    mujoco.mj_kinematics(m, d)
    name = lambda kind, i: mujoco.mj_id2name(m, kind, i)
    bodies = []
    for b in range(1, m.nbody):
        parent = int(m.body_parentid[b])
        bodies.append({
            "name": name(mujoco.mjtObj.mjOBJ_BODY, b),
            "parent": name(mujoco.mjtObj.mjOBJ_BODY, parent) if parent > 0 else None,
            "mass_kg": float(m.body_mass[b]),
            "pos_m": [float(v) for v in d.xpos[b]],
            "quat_wxyz": [float(v) for v in d.xquat[b]],
        })
    joints = []
    for j in range(m.njnt):
        joints.append({
            "name": name(mujoco.mjtObj.mjOBJ_JOINT, j),
            "type": TYPES[int(m.jnt_type[j])],
            "body": name(mujoco.mjtObj.mjOBJ_BODY, int(m.jnt_bodyid[j])),
            "axis": [float(v) for v in d.xaxis[j]],
            "anchor_m": [float(v) for v in d.xanchor[j]],
            "range_rad": [float(v) for v in m.jnt_range[j]] if m.jnt_limited[j] else None,
        })
    geoms = []
    for g in range(m.ngeom):
        body = int(m.geom_bodyid[g])
        if body == 0:
            continue
        geoms.append({
            "name": name(mujoco.mjtObj.mjOBJ_GEOM, g),
            "body": name(mujoco.mjtObj.mjOBJ_BODY, body),
            "pos_m": [float(v) for v in d.geom_xpos[g]],
        })
    # The posed configuration: hinge k (in MuJoCo's order) at 0.6·sin(1.3·k + 0.4) rad,
    # clipped 0.05 rad inside its range.
    angles = {}
    for j in range(m.njnt):
        if int(m.jnt_type[j]) != mujoco.mjtJoint.mjJNT_HINGE:
            continue
        a = 0.6 * math.sin(1.3 * j + 0.4)
        if m.jnt_limited[j]:
            lo, hi = m.jnt_range[j]
            a = min(max(a, lo + 0.05), hi - 0.05)
        d.qpos[m.jnt_qposadr[j]] = a
        angles[name(mujoco.mjtObj.mjOBJ_JOINT, j)] = float(a)
    mujoco.mj_kinematics(m, d)
    posed = {
        "angles_rad": angles,
        "bodies": {
            name(mujoco.mjtObj.mjOBJ_BODY, b): {
                "pos_m": [float(v) for v in d.xpos[b]],
                "quat_wxyz": [float(v) for v in d.xquat[b]],
            }
            for b in range(1, m.nbody)
        },
    }
    out = {
        "generated_by": "scripts/gen_mjcf_reference.py with mujoco " + mujoco.__version__,
        "model": "dm_control 1.0.54 suite/humanoid_CMU.xml (Apache-2.0)",
        "total_mass_kg": float(sum(m.body_mass)),
        "bodies": bodies,
        "joints": joints,
        "geoms": geoms,
        "posed": posed,
    }
    with open(OUT, "w", encoding="utf-8") as f:
        json.dump(out, f, indent=1)
        f.write("\n")
    print(f"wrote {OUT}: {len(bodies)} bodies, {len(joints)} joints, "
          f"{out['total_mass_kg']:.4f} kg", file=sys.stderr)


if __name__ == "__main__":
    main()
