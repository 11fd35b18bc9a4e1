#!/usr/bin/env python3
"""Generate independent forward-kinematics reference numbers for the DeepMimic humanoid3d
with PyBullet. The output is the fixture crates/motion/tests/fixtures/pybullet_fk_walk.json.

What it does
------------
1. Loads PyBullet's own port of the DeepMimic humanoid, ``pybullet_data/humanoid/humanoid.urdf``
   (Erwin Coumans' port, shipped in the pybullet wheel), the same way
   ``pybullet_envs/deep_mimic/env/humanoid_stable_pd.py`` does: ``globalScaling=0.25`` (the URDF
   is written at DeepMimic's x4 world scale) and ``flags=URDF_MAINTAIN_LINK_ORDER``. The base is
   floating (``useFixedBase=False``) so that a base velocity can be set.
2. Reads frame ``--frame`` (default 0) of a DeepMimic motion clip (default humanoid3d_walk.txt)
   and poses the model with it, using resetBasePositionAndOrientation / resetJointStateMultiDof,
   as ``humanoid_stable_pd.initializePose`` does.
3. Builds a 43-slot velocity vector: the raw (unfiltered) forward difference between that frame
   and the next one (spec section 3), and sets it with resetBaseVelocity / resetJointStateMultiDof.
4. Records, for each of the 15 DeepMimic joints: the joint origin, the joint frame rotation, the
   body centre of mass, and the body's COM linear and angular velocity, all in world coordinates;
   plus the total mass, the whole-body COM and the whole-body COM velocity.
5. Runs sanity checks (printed to stderr; the script exits non-zero if one fails): the URDF
   geometry/masses against DeepMimic's humanoid3d.txt, chest = root + R_root*(0, 0.236151, 0),
   the right hip at +z, every link frame equal to the DeepMimic joint frame recomputed by hand
   from the pose, and every reported velocity against a central finite difference of pure FK
   (no physics step is ever taken).

How to run
----------
    python3 -m venv /tmp/pbvenv && /tmp/pbvenv/bin/pip install pybullet==3.2.7 numpy
    /tmp/pbvenv/bin/python scripts/gen_pybullet_fk.py

It writes crates/motion/tests/fixtures/pybullet_fk_walk.json (``--out PATH`` to change,
``--out -`` for stdout, but pybullet itself prints a banner and URDF warnings on stdout) and
prints the check results on stderr; the exit status is 1 if any check failed. ``--clip`` and
``--character`` default to the first existing file among data/..., shared/data/deepmimic/...
(relative to the repo root) and /work/shared/data/deepmimic/... . The output is deterministic.

Precision
---------
PyBullet 3.2.7 holds orientations and the scaled URDF offsets only to float32 precision, so the
numbers agree with an exact double-precision FK to ~5e-8 m / ~4e-8 per quaternion component
(checked below), and angular velocities to ~1e-5 rad/s or better. A test tolerance of 1e-4
(m, m/s, rad/s) is ample; 1e-6 would already be tight. JSON floats are written with repr()
(shortest round-trip form, up to 17 significant digits); tiny values such as -4.7e-10 in the
root position are that float32 noise, not signal.

Conventions (all of them)
-------------------------
* Units: metres, kilograms, seconds, radians.
* World frame: DeepMimic's, y up, character facing +x, +z = character's right. PyBullet's world is
  used as is: the DeepMimic port sets gravity (0, -9.8, 0) and COV_ENABLE_Y_AXIS_UP (a GUI camera
  setting only) and feeds DeepMimic's y-up root pose straight into PyBullet. **No axis
  conversion** is applied anywhere.
* Quaternions: DeepMimic files and this JSON use (w, x, y, z); PyBullet uses (x, y, z, w). The
  conversion is done only at the PyBullet call boundary. Every input quaternion is normalised
  first (DeepMimic normalises all quaternions on load). Output rotations are sign-canonicalised
  to w >= 0 (q and -q are the same rotation; compare up to sign).
* Joint/link mapping: with URDF_MAINTAIN_LINK_ORDER, PyBullet link index j is DeepMimic joint id j
  (j = 0..14; the script asserts the names). The URDF has an extra massless-ish dummy base link
  "base" (mass 1e-4 kg, inertial origin at its link origin) and link 0 "root" (the 6 kg pelvis)
  attached to it by a fixed joint at identity. So the DeepMimic root joint frame = the URDF "base"
  link frame = the "root" link frame, and the DeepMimic root body = link 0.
* Base COM gotcha: resetBasePositionAndOrientation / getBasePositionAndOrientation /
  resetBaseVelocity / getBaseVelocity all refer to the base's inertial (COM) frame. The script
  handles the general case (base COM = root joint pos + R_root * localInertialPos(base), and the
  base COM velocity = v_root + w x (R_root * localInertialPos)), but for this URDF the base's
  localInertialPos is (0, 0, 0), so the base COM coincides with the root joint. The pelvis COM
  offset (0, 0.07, 0) belongs to link 0, which is read with getLinkState like every other link.
* joint_pos_m: getLinkState(...)[4] worldLinkFramePosition, the URDF link frame origin = the
  DeepMimic joint origin. joint_rot_wxyz: getLinkState(...)[5] worldLinkFrameOrientation. The URDF
  joints all have rpy = 0, so the URDF link frames have the same orientation as DeepMimic's joint
  frames (AttachTheta = 0 everywhere); the script checks this numerically for every joint.
* body_com_m: getLinkState(...)[0] linkWorldPosition, the link's COM. body_lin_vel_m_per_s /
  body_ang_vel_rad_per_s: getLinkState(..., computeLinkVelocity=1)[6] / [7], the COM's world
  linear velocity and the world angular velocity (checked against finite differences of [0]/[1]).
* Frame values: "frame_values" are the 44 numbers of the clip frame exactly as in the file:
  [dt, root_pos(3), root_quat(w,x,y,z), chest q4, neck q4, right_hip q4, right_knee, right_ankle q4,
  right_shoulder q4, right_elbow, left_hip q4, left_knee, left_ankle q4, left_shoulder q4,
  left_elbow]; local rotations are relative to the parent joint frame.
* velocity_input_43: DeepMimic's 43-slot layout, filled with the raw forward difference from frame
  f to frame f+1 with dt = frame f's dt (spec section 3, cKinTree::CalcVel, no Butterworth filter):
    [0:3]  root linear velocity, world   = (p1 - p0) / dt
    [3:6]  root angular velocity, world  = axis*angle(q1 * q0^-1) / dt,  [6] = 0 pad
    spherical: child-local angular velocity = axis*angle(q0^-1 * q1) / dt, then one 0 pad
    revolute (knees, elbows, about local z): (theta1 - theta0) / dt
  axis*angle takes the shortest arc (the difference quaternion is flipped to w >= 0 first).
  PyBullet expects the same frames: resetBaseVelocity takes world-frame linear (of the base COM)
  and angular velocity; resetJointStateMultiDof on a spherical joint takes the child's angular
  velocity relative to the parent expressed in the child (joint) frame -- the same convention the
  port's ComputeAngVelRel uses, and verified here by finite differences.
* total_mass_kg, com_m, com_vel_m_per_s: over the 15 DeepMimic bodies (PyBullet links 0..14).
  The 1e-4 kg dummy base is excluded (including it moves the COM by < 1e-6 m).
"""

import argparse
import json
import os
import sys

import numpy as np
import pybullet as p
import pybullet_data

NAMES = ["root", "chest", "neck", "right_hip", "right_knee", "right_ankle", "right_shoulder",
         "right_elbow", "right_wrist", "left_hip", "left_knee", "left_ankle", "left_shoulder",
         "left_elbow", "left_wrist"]
PARENT = [-1, 0, 1, 0, 3, 4, 1, 6, 7, 0, 9, 10, 1, 12, 13]
TYPE = ["free", "spherical", "spherical", "spherical", "revolute", "spherical", "spherical",
        "revolute", "fixed", "spherical", "revolute", "spherical", "spherical", "revolute", "fixed"]
NDOF_POSE = {"spherical": 4, "revolute": 1, "fixed": 0}
GLOBAL_SCALING = 0.25
# PyBullet 3.2.7 keeps orientations (and the scaled URDF offsets) only to float32 precision,
# so geometric agreement is ~1e-7 relative, not 1e-15.
TOL_GEOM = 1e-6      # URDF vs character file, metres / kg
TOL_FRAME = 1e-6     # link frame vs hand-computed DeepMimic joint frame (m, quaternion comps)
TOL_FD_LIN = 1e-6    # COM linear velocity vs central finite difference (m/s)
TOL_FD_ANG = 5e-5    # angular velocity vs finite difference (rad/s), see check_velocities

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DEFAULT_OUT = "crates/motion/tests/fixtures/pybullet_fk_walk.json"


# ---------------------------------------------------------------- quaternion helpers (w,x,y,z)
def qnorm(q):
    q = np.asarray(q, dtype=float)
    return q / np.linalg.norm(q)


def qmul(a, b):
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return np.array([aw * bw - ax * bx - ay * by - az * bz,
                     aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw])


def qconj(q):
    return np.array([q[0], -q[1], -q[2], -q[3]])


def qcanon(q):
    return q if q[0] >= 0 else -q


def q_to_axis_angle(q):
    """Rotation vector (axis * angle), shortest arc."""
    q = qcanon(qnorm(q))
    s = np.linalg.norm(q[1:])
    if s < 1e-15:
        return np.zeros(3)
    return q[1:] / s * (2.0 * np.arctan2(s, q[0]))


def axis_angle_to_q(v):
    a = np.linalg.norm(v)
    if a < 1e-300:
        return np.array([1.0, 0.0, 0.0, 0.0])
    return np.concatenate([[np.cos(a / 2)], np.sin(a / 2) * v / a])


def qrot(q, v):
    return qmul(qmul(q, np.concatenate([[0.0], v])), qconj(q))[1:]


def q_about_z(theta):
    return np.array([np.cos(theta / 2), 0.0, 0.0, np.sin(theta / 2)])


def to_pb(q):   # (w,x,y,z) -> (x,y,z,w)
    return [q[1], q[2], q[3], q[0]]


def from_pb(q):  # (x,y,z,w) -> (w,x,y,z)
    return np.array([q[3], q[0], q[1], q[2]])


# ---------------------------------------------------------------- DeepMimic pose / velocity
def split_frame(frame):
    """44-number frame -> (root_pos, root_quat, {joint id: local q (w,x,y,z) or angle})."""
    vals = np.asarray(frame[1:], dtype=float)
    root_pos, root_q = vals[0:3], qnorm(vals[3:7])
    local, i = {}, 7
    for j in range(1, 15):
        n = NDOF_POSE[TYPE[j]]
        if n == 4:
            local[j] = qnorm(vals[i:i + 4])
        elif n == 1:
            local[j] = float(vals[i])
        i += n
    assert i == 43
    return root_pos, root_q, local


def forward_difference_vel43(f0, f1):
    """Raw DeepMimic velocity (43 slots) between two frames, dt = f0[0]."""
    dt = float(f0[0])
    p0, q0, l0 = split_frame(f0)
    p1, q1, l1 = split_frame(f1)
    vel = [*((p1 - p0) / dt), *(q_to_axis_angle(qmul(q1, qconj(q0))) / dt), 0.0]
    for j in range(1, 15):
        if TYPE[j] == "spherical":
            vel += [*(q_to_axis_angle(qmul(qconj(l0[j]), l1[j])) / dt), 0.0]
        elif TYPE[j] == "revolute":
            vel.append((l1[j] - l0[j]) / dt)
    assert len(vel) == 43
    return [float(x) for x in vel]


def split_vel43(vel):
    vel = np.asarray(vel, dtype=float)
    lin, ang, local, i = vel[0:3], vel[3:6], {}, 7
    for j in range(1, 15):
        if TYPE[j] == "spherical":
            local[j] = vel[i:i + 3]
            i += 4
        elif TYPE[j] == "revolute":
            local[j] = float(vel[i])
            i += 1
    assert i == 43
    return lin, ang, local


def integrate_pose(root_pos, root_q, local, vel, h, spherical_frame="child"):
    """Pose after time h at constant velocity, in DeepMimic's frame conventions:
    root angular velocity world (left-multiplied), spherical child-local (right-multiplied).
    spherical_frame="parent" left-multiplies instead (only used to show that it is wrong)."""
    lin, ang, wloc = split_vel43(vel)
    new_local = {}
    for j, v in local.items():
        if TYPE[j] == "spherical":
            dq = axis_angle_to_q(wloc[j] * h)
            new_local[j] = qmul(v, dq) if spherical_frame == "child" else qmul(dq, v)
        else:
            new_local[j] = v + wloc[j] * h
    return root_pos + lin * h, qmul(axis_angle_to_q(ang * h), root_q), new_local


# ---------------------------------------------------------------- PyBullet
def load_humanoid():
    p.connect(p.DIRECT)
    p.setAdditionalSearchPath(pybullet_data.getDataPath())
    p.configureDebugVisualizer(p.COV_ENABLE_Y_AXIS_UP, 1)  # as the port; GUI camera only
    p.setGravity(0, -9.8, 0)                                # as the port; unused (no stepping)
    body = p.loadURDF("humanoid/humanoid.urdf", [0, 0, 0], globalScaling=GLOBAL_SCALING,
                      useFixedBase=False, flags=p.URDF_MAINTAIN_LINK_ORDER)
    assert p.getNumJoints(body) == 15
    for j in range(15):
        info = p.getJointInfo(body, j)
        assert info[12].decode() == NAMES[j], (j, info[12])
        assert info[16] == (PARENT[j] if j > 0 else -1), (j, info[16])
    return body


def set_state(body, root_pos, root_q, local, vel=None):
    lin, ang, wloc = split_vel43(vel if vel is not None else [0.0] * 43)
    base_off = np.array(p.getDynamicsInfo(body, -1)[3])   # base inertial offset, local frame
    arm = qrot(root_q, base_off)
    p.resetBasePositionAndOrientation(body, (root_pos + arm).tolist(), to_pb(root_q))
    p.resetBaseVelocity(body, (lin + np.cross(ang, arm)).tolist(), ang.tolist())
    for j in range(1, 15):
        if TYPE[j] == "spherical":
            p.resetJointStateMultiDof(body, j, to_pb(local[j]), targetVelocity=wloc[j].tolist())
        elif TYPE[j] == "revolute":
            p.resetJointStateMultiDof(body, j, [local[j]], targetVelocity=[wloc[j]])


def read_links(body):
    out = []
    for j in range(15):
        s = p.getLinkState(body, j, computeLinkVelocity=1, computeForwardKinematics=1)
        out.append({"com": np.array(s[0]), "com_rot": from_pb(s[1]),
                    "frame_pos": np.array(s[4]), "frame_rot": from_pb(s[5]),
                    "lin_vel": np.array(s[6]), "ang_vel": np.array(s[7])})
    return out


# ---------------------------------------------------------------- checks
FAILED = []


def check(label, err, tol):
    ok = err <= tol
    print(f"[{'ok' if ok else 'FAIL'}] {label}: {err:.3e} (tol {tol:.0e})", file=sys.stderr)
    if not ok:
        FAILED.append(label)


def check_against_character(body, character_path):
    """Joint offsets, body COM offsets and masses of the scaled URDF vs humanoid3d.txt."""
    with open(character_path) as f:
        char = json.load(f)
    joints, bodies = char["Skeleton"]["Joints"], char["BodyDefs"]
    set_state(body, np.zeros(3), np.array([1.0, 0, 0, 0]),
              {j: (np.array([1.0, 0, 0, 0]) if TYPE[j] == "spherical" else 0.0)
               for j in range(1, 15) if TYPE[j] != "fixed"})
    links = read_links(body)
    worst_off = worst_rot = worst_com = worst_mass = 0.0
    for j in range(15):
        jd, bd = joints[j], bodies[j]
        assert jd["Name"] == NAMES[j] and jd["Parent"] == PARENT[j]
        if j > 0:
            par = links[PARENT[j]]
            rel = qrot(qconj(par["frame_rot"]), links[j]["frame_pos"] - par["frame_pos"])
            attach = [jd["AttachX"], jd["AttachY"], jd["AttachZ"]]
            worst_off = max(worst_off, np.abs(rel - attach).max())
            rel_q = qcanon(qmul(qconj(par["frame_rot"]), links[j]["frame_rot"]))
            worst_rot = max(worst_rot, np.abs(rel_q - [1, 0, 0, 0]).max())
        com_local = np.array(p.getDynamicsInfo(body, j)[3])
        body_attach = [bd["AttachX"], bd["AttachY"], bd["AttachZ"]]
        worst_com = max(worst_com, np.abs(com_local - body_attach).max())
        worst_mass = max(worst_mass, abs(p.getDynamicsInfo(body, j)[0] - bd["Mass"]))
        assert all(bd.get(k, 0) == 0 for k in ("AttachThetaX", "AttachThetaY", "AttachThetaZ"))
        assert all(jd.get(k, 0) == 0 for k in ("AttachThetaX", "AttachThetaY", "AttachThetaZ"))
        if TYPE[j] == "revolute":
            assert tuple(p.getJointInfo(body, j)[13]) == (0.0, 0.0, 1.0)
    check("URDF joint offsets vs humanoid3d.txt Attach*", worst_off, TOL_GEOM)
    check("URDF joint frame rotations vs identity (AttachTheta = 0)", worst_rot, TOL_GEOM)
    check("URDF body COM offsets vs humanoid3d.txt BodyDefs Attach*", worst_com, TOL_GEOM)
    check("URDF link masses vs humanoid3d.txt BodyDefs Mass", worst_mass, TOL_GEOM)
    base = p.getDynamicsInfo(body, -1)
    print(f"note: dummy base link mass {base[0]} kg, inertial offset {base[3]} "
          f"(excluded from totals)", file=sys.stderr)
    print(f"note: total mass of links 0..14 = {sum(b['Mass'] for b in bodies)} kg "
          f"(humanoid3d.txt)", file=sys.stderr)
    return [np.array([jd["AttachX"], jd["AttachY"], jd["AttachZ"]]) for jd in joints]


def check_frames(links, offsets, root_pos, root_q, local):
    """Recompute DeepMimic joint frames by hand (humanoid3d.txt offsets, DeepMimic FK rules)."""
    pos, rot = [None] * 15, [None] * 15
    pos[0], rot[0] = root_pos, root_q
    worst_p = worst_q = 0.0
    for j in range(1, 15):
        par = PARENT[j]
        off = offsets[j]   # joint origin in the parent joint frame (humanoid3d.txt Attach*)
        if TYPE[j] == "spherical":
            lq = local[j]
        elif TYPE[j] == "revolute":
            lq = q_about_z(local[j])
        else:
            lq = np.array([1.0, 0, 0, 0])
        pos[j] = pos[par] + qrot(rot[par], off)
        rot[j] = qmul(rot[par], lq)
    for j in range(15):
        worst_p = max(worst_p, np.abs(pos[j] - links[j]["frame_pos"]).max())
        worst_q = max(worst_q, np.abs(qcanon(rot[j]) - qcanon(links[j]["frame_rot"])).max())
        com_vs_frame = qcanon(links[j]["com_rot"]) - qcanon(links[j]["frame_rot"])
        worst_q = max(worst_q, np.abs(com_vs_frame).max())
    check("link frame positions vs hand-chained DeepMimic joint frames", worst_p, TOL_FRAME)
    check("link frame rotations vs parent_rot * local_rot (and COM frame = link frame)",
          worst_q, TOL_FRAME)


def fd_link_motion(body, root_pos, root_q, local, vel, h, spherical_frame="child"):
    """Central differences of pure FK (poses at t +- h, no physics step): per link the COM
    velocity and the world angular velocity (from R(t+h) R(t-h)^T)."""
    plus = integrate_pose(root_pos, root_q, local, vel, +h, spherical_frame)
    minus = integrate_pose(root_pos, root_q, local, vel, -h, spherical_frame)
    set_state(body, *plus)
    lp = read_links(body)
    set_state(body, *minus)
    lm = read_links(body)
    v = np.array([(lp[j]["com"] - lm[j]["com"]) / (2 * h) for j in range(15)])
    vf = np.array([(lp[j]["frame_pos"] - lm[j]["frame_pos"]) / (2 * h) for j in range(15)])
    w = np.array([q_to_axis_angle(qmul(lp[j]["frame_rot"], qconj(lm[j]["frame_rot"]))) / (2 * h)
                  for j in range(15)])
    return v, vf, w


def check_velocities(body, links, root_pos, root_q, local, vel):
    """Reported velocities vs finite differences of pure FK.

    PyBullet returns positions to ~1e-15 but orientations only to float32 precision (~6e-8),
    so the angular check uses a larger step with Richardson extrapolation, (4 D(h) - D(2h)) / 3,
    h = 1e-2, which leaves ~1e-5 rad/s of noise; a wrong velocity frame convention gives errors
    of order 1 rad/s (printed below for the parent-frame alternative)."""
    lin_v = np.array([l["lin_vel"] for l in links])
    ang_v = np.array([l["ang_vel"] for l in links])
    v_fd, vf_fd, _ = fd_link_motion(body, root_pos, root_q, local, vel, 1e-5)
    check("link COM linear velocity vs finite difference of COM position (h=1e-5)",
          np.abs(v_fd - lin_v).max(), TOL_FD_LIN)
    print(f"note: getLinkState linear velocity vs FD of the link *frame* origin differs by up to "
          f"{np.abs(vf_fd - lin_v).max():.3e} m/s (so [6] is the COM velocity)", file=sys.stderr)
    h = 1e-2
    w_h = fd_link_motion(body, root_pos, root_q, local, vel, h)[2]
    w_2h = fd_link_motion(body, root_pos, root_q, local, vel, 2 * h)[2]
    check("link angular velocity vs finite difference of link rotation (Richardson, h=1e-2)",
          np.abs((4 * w_h - w_2h) / 3 - ang_v).max(), TOL_FD_ANG)
    v_par, _, w_par = fd_link_motion(body, root_pos, root_q, local, vel, 1e-5, "parent")
    print(f"note: had PyBullet wanted spherical joint velocities in the parent frame, the FD "
          f"mismatch would be {np.abs(v_par - lin_v).max():.3e} m/s / "
          f"{np.abs(w_par - ang_v).max():.3e} rad/s -> child-local is the right frame",
          file=sys.stderr)
    # the base API: getBaseVelocity is the base COM velocity (= root joint here)
    set_state(body, root_pos, root_q, local, vel)
    bl, ba = p.getBaseVelocity(body)
    lin, ang, _ = split_vel43(vel)
    check("getBaseVelocity vs velocity_input root lin/ang",
          max(np.abs(np.array(bl) - lin).max(), np.abs(np.array(ba) - ang).max()), 1e-12)


def find_default(*rel):
    cands = [os.path.join(REPO, "data", *rel),
             os.path.join(REPO, "shared", "data", "deepmimic", *rel),
             os.path.join("/work/shared/data/deepmimic", *rel)]
    for c in cands:
        if os.path.exists(c):
            return c
    return cands[-1]


def r(v):
    return [float(x) for x in v]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--clip", default=find_default("motions", "humanoid3d_walk.txt"))
    ap.add_argument("--character", default=find_default("characters", "humanoid3d.txt"))
    ap.add_argument("--frame", type=int, default=0)
    ap.add_argument("--out", default=os.path.join(REPO, DEFAULT_OUT),
                    help=f"output JSON path (default: {DEFAULT_OUT}); '-' = stdout (note that "
                         "pybullet itself prints banners/warnings to stdout)")
    args = ap.parse_args()

    with open(args.clip) as f:
        clip = json.load(f)
    frames = clip["Frames"]
    f0, f1 = frames[args.frame], frames[args.frame + 1]
    assert len(f0) == 44
    vel = forward_difference_vel43(f0, f1)
    root_pos, root_q, local = split_frame(f0)

    body = load_humanoid()
    offsets = check_against_character(body, args.character)

    set_state(body, root_pos, root_q, local, vel)
    links = read_links(body)
    check_frames(links, offsets, root_pos, root_q, local)

    # base (root joint) frame via the base API, cross-checked against link 0
    bpos, born = p.getBasePositionAndOrientation(body)
    base_frame = np.array(bpos) - qrot(from_pb(born), np.array(p.getDynamicsInfo(body, -1)[3]))
    check("base link frame vs link 0 ('root') frame vs DeepMimic root pos",
          max(np.abs(base_frame - links[0]["frame_pos"]).max(),
              np.abs(base_frame - root_pos).max()), TOL_FRAME)

    # spec sanity checks
    chest_expect = root_pos + qrot(root_q, np.array([0.0, 0.236151, 0.0]))
    check("chest joint = root + R_root*(0, 0.236151, 0)",
          np.abs(links[1]["frame_pos"] - chest_expect).max(), 1e-5)
    rhip_local = qrot(qconj(root_q), links[3]["frame_pos"] - root_pos)
    check("right hip in root frame = (0, 0, +0.084887)",
          np.abs(rhip_local - [0, 0, 0.084887]).max(), TOL_FRAME)
    print(f"note: root height = {root_pos[1]:.6f} m", file=sys.stderr)

    masses = [p.getDynamicsInfo(body, j)[0] for j in range(15)]
    total = float(sum(masses))
    com = sum(m * l["com"] for m, l in zip(masses, links)) / total
    com_vel = sum(m * l["lin_vel"] for m, l in zip(masses, links)) / total

    check_velocities(body, links, root_pos, root_q, local, vel)

    out = {
        "generator": "scripts/gen_pybullet_fk.py",
        "pybullet_version": "3.2.7",
        "urdf": "pybullet_data/humanoid/humanoid.urdf (globalScaling 0.25)",
        "clip": os.path.basename(args.clip),
        "frame": args.frame,
        "frame_values": [float(x) for x in f0],
        "velocity_input_43": vel,
        "axis_conversion": "none",
        "total_mass_kg": total,
        "com_m": r(com),
        "com_vel_m_per_s": r(com_vel),
        "joints": [{"name": NAMES[j],
                    "joint_pos_m": r(l["frame_pos"]),
                    "joint_rot_wxyz": r(qcanon(l["frame_rot"])),
                    "body_com_m": r(l["com"]),
                    "body_lin_vel_m_per_s": r(l["lin_vel"]),
                    "body_ang_vel_rad_per_s": r(l["ang_vel"])} for j, l in enumerate(links)],
    }
    text = json.dumps(out, indent=1) + "\n"
    if args.out != "-":
        os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
        with open(args.out, "w") as f:
            f.write(text)
        print(f"wrote {args.out}", file=sys.stderr)
    else:
        sys.stdout.write(text)
    p.disconnect()
    if FAILED:
        print(f"{len(FAILED)} check(s) FAILED: {FAILED}", file=sys.stderr)
        sys.exit(1)


if __name__ == "__main__":
    main()
