#!/usr/bin/env python3
"""Independent reference numbers for DeepMimic motion-clip sampling and reference velocities.

Output: crates/motion/tests/fixtures/walk_sampling_reference.json, used by the Rust tests of the
`motion` crate to check clip loading, pose sampling and the (filtered) reference velocities.

This is an INDEPENDENT implementation, written from the behaviour of the original DeepMimic
code (anim/Motion.cpp, anim/KinTree.cpp `CalcVel`, util/MathUtil.cpp `ButterworthFilter`;
summarised in docs/DEEPMIMIC.md sections 1 and 3). It was NOT written from, and does not share code with,
our Rust implementation. Plain Python 3.11 standard library only (json, math), double precision.

What it implements
------------------
* Load: frame start times = cumulative dt; duration = start time of the last frame (the last
  frame's dt is ignored); every quaternion (stored w,x,y,z) is normalised on load.
* Sampling at t (wrap clip): cycles = floor(t/duration), t_local = t - cycles*duration; segment i =
  largest i with start[i] <= t_local (binary search, at most n-2); alpha = (t_local - start[i]) /
  (start[i+1] - start[i]); root position lerp + cycles*(root_pos[last] - root_pos[first]);
  root and spherical rotations slerp (shortest path); revolute angles lerp;
  phase = (t/duration) mod 1.
* Frame velocities: forward differences frame i -> i+1 with dt_i: root linear (p1-p0)/dt (world),
  root angular rotvec(q1*q0^-1)/dt (world), spherical rotvec(q0^-1*q1)/dt (child-local),
  revolute (a1-a0)/dt; rotvec = axis*angle, angle in [-pi, pi]. The last frame copies the
  previous one. Each of the 34 scalar columns is then filtered with DeepMimic's zero-phase
  (forward then backward) 2nd-order Butterworth low-pass, cutoff 6 Hz, fs = 1/dt of frame 0.
  Velocity at a query time = lerp of the segment's two frame velocities with alpha.

How to run
----------
    python3 scripts/gen_clip_reference.py [--clip PATH] [--out PATH|-]

Run from anywhere; paths default relative to the repository root. The clip defaults to the first
existing file among data/motions/humanoid3d_walk.txt, shared/data/deepmimic/motions/... and
/work/shared/data/deepmimic/motions/... . Sanity checks are printed on stderr and the exit
status is 1 if one fails. The output is deterministic.
"""

import json
import math
import os
import sys

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CLIP_NAME = "humanoid3d_walk.txt"
CLIP_CANDIDATES = [
    os.path.join(REPO, "data", "motions", CLIP_NAME),
    os.path.join(REPO, "shared", "data", "deepmimic", "motions", CLIP_NAME),
    os.path.join("/work/shared/data/deepmimic/motions", CLIP_NAME),
]
DEFAULT_OUT = os.path.join(REPO, "crates", "motion", "tests", "fixtures",
                           "walk_sampling_reference.json")

# Non-root joints with values, in file order (fixed wrist joints have none).
JOINTS = [
    ("chest", "sph"), ("neck", "sph"), ("right_hip", "sph"), ("right_knee", "rev"),
    ("right_ankle", "sph"), ("right_shoulder", "sph"), ("right_elbow", "rev"),
    ("left_hip", "sph"), ("left_knee", "rev"), ("left_ankle", "sph"),
    ("left_shoulder", "sph"), ("left_elbow", "rev"),
]
SPH_NAMES = [n for n, k in JOINTS if k == "sph"]
REV_NAMES = [n for n, k in JOINTS if k == "rev"]

SAMPLE_TIMES = [0.0, 0.01, 0.5, 0.61234, 1.2666, 1.3, 2.0, 3.7, -0.25, 10.123]
VEL_FRAMES = [0, 1, 19, 37, 38]
CUTOFF_HZ = 6.0

# --------------------------------------------------------------------------------------------
# Quaternions: tuples (w, x, y, z)


def q_norm(q):
    n = math.sqrt(sum(c * c for c in q))
    return tuple(c / n for c in q)


def q_mul(a, b):
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (
        aw * bw - ax * bx - ay * by - az * bz,
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
    )


def q_conj(q):
    # inverse of a unit quaternion
    return (q[0], -q[1], -q[2], -q[3])


def q_slerp(q0, q1, t):
    """Shortest-path slerp: flip q1 when dot < 0."""
    d = sum(a * b for a, b in zip(q0, q1))
    if d < 0.0:
        q1 = tuple(-c for c in q1)
        d = -d
    if d >= 1.0 - 1e-15:
        # (numerically) identical rotations: normalised lerp
        return q_norm(tuple((1.0 - t) * a + t * b for a, b in zip(q0, q1)))
    theta = math.acos(d)
    s = math.sin(theta)
    s0 = math.sin((1.0 - t) * theta) / s
    s1 = math.sin(t * theta) / s
    return tuple(s0 * a + s1 * b for a, b in zip(q0, q1))


def q_rotvec(q):
    """axis*angle with angle in [-pi, pi] (the shortest rotation)."""
    w, x, y, z = q
    if w < 0.0:
        w, x, y, z = -w, -x, -y, -z
    s = math.sqrt(x * x + y * y + z * z)
    if s < 1e-300:
        return [0.0, 0.0, 0.0]
    angle = 2.0 * math.atan2(s, w)  # in [0, pi]
    k = angle / s
    return [k * x, k * y, k * z]


def q_to_xyzw_pos_w(q):
    w, x, y, z = q
    if w < 0.0:
        w, x, y, z = -w, -x, -y, -z
    return [x, y, z, w]


# --------------------------------------------------------------------------------------------
# Clip


class Clip:
    def __init__(self, path):
        with open(path) as f:
            doc = json.load(f)
        self.loop = doc.get("Loop", "none")
        self.cutoff = float(doc.get("VelFilterCutoff", CUTOFF_HZ))
        raw = doc["Frames"]
        self.n = len(raw)
        self.dt = [float(fr[0]) for fr in raw]
        self.start = []
        acc = 0.0
        for i in range(self.n):
            self.start.append(acc)
            acc += self.dt[i]
        self.duration = self.start[-1]
        self.frames = [self._parse(fr) for fr in raw]
        f0, fl = self.frames[0], self.frames[-1]
        self.cycle_delta = [fl["root_pos"][k] - f0["root_pos"][k] for k in range(3)]
        self.raw_vel = self._frame_vels()
        self.vel = self._filter_vels(self.raw_vel)

    @staticmethod
    def _parse(fr):
        assert len(fr) == 44, len(fr)
        v = [float(x) for x in fr[1:]]
        out = {"root_pos": v[0:3], "root_rot": q_norm(tuple(v[3:7])), "sph": {}, "rev": {}}
        k = 7
        for name, kind in JOINTS:
            if kind == "sph":
                out["sph"][name] = q_norm(tuple(v[k:k + 4]))
                k += 4
            else:
                out["rev"][name] = v[k]
                k += 1
        assert k == 43
        return out

    # ---- sampling

    def segment(self, t):
        """returns (cycles, i, alpha)"""
        if self.loop == "wrap":
            cycles = math.floor(t / self.duration)
            tl = t - cycles * self.duration
        else:
            cycles = 0
            tl = min(max(t, 0.0), self.duration)
        lo, hi = 0, self.n - 2  # largest i in [0, n-2] with start[i] <= tl
        if tl < self.start[0]:
            i = 0
        else:
            while lo < hi:
                mid = (lo + hi + 1) // 2
                if self.start[mid] <= tl:
                    lo = mid
                else:
                    hi = mid - 1
            i = lo
        alpha = (tl - self.start[i]) / (self.start[i + 1] - self.start[i])
        return cycles, i, alpha

    def phase(self, t):
        if self.loop == "wrap":
            p = (t / self.duration) % 1.0
            return p if p < 1.0 else 0.0
        return min(max(t / self.duration, 0.0), 1.0)

    def sample_pose(self, t):
        cycles, i, a = self.segment(t)
        f0, f1 = self.frames[i], self.frames[i + 1]
        pos = [(1.0 - a) * f0["root_pos"][k] + a * f1["root_pos"][k] + cycles * self.cycle_delta[k]
               for k in range(3)]
        rot = q_slerp(f0["root_rot"], f1["root_rot"], a)
        sph = {n: q_slerp(f0["sph"][n], f1["sph"][n], a) for n in SPH_NAMES}
        rev = {n: (1.0 - a) * f0["rev"][n] + a * f1["rev"][n] for n in REV_NAMES}
        return pos, rot, sph, rev

    def sample_vel(self, t):
        _, i, a = self.segment(t)
        v0, v1 = self.vel[i], self.vel[i + 1]
        return [(1.0 - a) * x + a * y for x, y in zip(v0, v1)]

    # ---- velocities; a frame velocity is a flat list of 34 columns:
    # root lin 3, root ang 3, then per joint in file order 3 (spherical) or 1 (revolute)

    def _frame_vels(self):
        vels = []
        for i in range(self.n - 1):
            f0, f1, dt = self.frames[i], self.frames[i + 1], self.dt[i]
            v = [(f1["root_pos"][k] - f0["root_pos"][k]) / dt for k in range(3)]
            v += [c / dt for c in q_rotvec(q_mul(f1["root_rot"], q_conj(f0["root_rot"])))]
            for name, kind in JOINTS:
                if kind == "sph":
                    dq = q_mul(q_conj(f0["sph"][name]), f1["sph"][name])
                    v += [c / dt for c in q_rotvec(dq)]
                else:
                    v.append((f1["rev"][name] - f0["rev"][name]) / dt)
            vels.append(v)
        vels.append(list(vels[-1]))
        return vels

    def _filter_vels(self, raw):
        if self.cutoff <= 0.0:
            return [list(v) for v in raw]
        fs = 1.0 / self.dt[0]
        ncol = len(raw[0])
        out = [list(v) for v in raw]
        for c in range(ncol):
            col = butterworth([v[c] for v in raw], fs, self.cutoff)
            for s in range(self.n):
                out[s][c] = col[s]
        return out


def butterworth(x, fs, cutoff):
    """DeepMimic's zero-phase 2nd-order Butterworth low-pass (forward then backward pass)."""
    wc = math.tan(math.pi * cutoff / fs)
    k1 = math.sqrt(2.0) * wc
    k2 = wc * wc
    a = k2 / (1.0 + k1 + k2)
    b = 2.0 * a
    c = a
    k3 = b / k2
    d = -2.0 * a + k3
    e = 1.0 - 2.0 * a - k3

    def one_pass(seq):
        xm1 = xm2 = ym1 = ym2 = seq[0]
        y_out = []
        for xs in seq:
            y = a * xs + b * xm1 + c * xm2 + d * ym1 + e * ym2
            xm2, xm1 = xm1, xs
            ym2, ym1 = ym1, y
            y_out.append(y)
        return y_out

    fwd = one_pass(list(x))
    bwd = one_pass(fwd[::-1])
    return bwd[::-1]


def vel_dict(v):
    out = {"root_lin_vel_m_per_s": v[0:3], "root_ang_vel_rad_per_s": v[3:6],
           "joint_ang_vel_rad_per_s": {}, "joint_angle_rate_rad_per_s": {}}
    k = 6
    for name, kind in JOINTS:
        if kind == "sph":
            out["joint_ang_vel_rad_per_s"][name] = v[k:k + 3]
            k += 3
        else:
            out["joint_angle_rate_rad_per_s"][name] = v[k]
            k += 1
    assert k == 34
    return out


# --------------------------------------------------------------------------------------------


def main(argv):
    clip_path, out_path = None, DEFAULT_OUT
    i = 0
    while i < len(argv):
        if argv[i] == "--clip":
            clip_path = argv[i + 1]
            i += 2
        elif argv[i] == "--out":
            out_path = argv[i + 1]
            i += 2
        else:
            print("usage: gen_clip_reference.py [--clip PATH] [--out PATH|-]", file=sys.stderr)
            return 2
    if clip_path is None:
        clip_path = next((p for p in CLIP_CANDIDATES if os.path.exists(p)), None)
        if clip_path is None:
            print("clip not found in: " + ", ".join(CLIP_CANDIDATES), file=sys.stderr)
            return 2

    clip = Clip(clip_path)

    samples = []
    for t in SAMPLE_TIMES:
        pos, rot, sph, rev = clip.sample_pose(t)
        s = {"t_secs": t, "phase": clip.phase(t), "root_pos_m": pos,
             "root_rot_xyzw": q_to_xyzw_pos_w(rot),
             "joint_rot_xyzw": {n: q_to_xyzw_pos_w(sph[n]) for n in SPH_NAMES},
             "joint_angle_rad": {n: rev[n] for n in REV_NAMES}}
        s.update(vel_dict(clip.sample_vel(t)))
        samples.append(s)

    filtered = []
    for k in VEL_FRAMES:
        d = {"frame": k}
        d.update(vel_dict(clip.vel[k]))
        filtered.append(d)

    doc = {
        "generator": "scripts/gen_clip_reference.py",
        "clip": os.path.basename(clip_path),
        "duration_secs": clip.duration,
        "cycle_delta_m": clip.cycle_delta,
        "samples": samples,
        "raw_frame_vel_0": vel_dict(clip.raw_vel[0]),
        "filtered_frame_vels": filtered,
    }

    # ---- sanity checks (stderr)
    ok = True

    def check(name, cond, detail=""):
        nonlocal ok
        ok = ok and cond
        print(("PASS " if cond else "FAIL ") + name + (": " + detail if detail else ""),
              file=sys.stderr)

    check("44 numbers x 39 frames", clip.n == 39, "n=%d" % clip.n)
    check("duration = 38*0.033332", abs(clip.duration - 38 * 0.033332) < 1e-12,
          "%.15g" % clip.duration)
    cd = clip.cycle_delta
    check("cycle delta ~ (1.239, 0, 0)",
          abs(cd[0] - 1.239) < 5e-3 and abs(cd[1]) < 1e-6 and abs(cd[2]) < 1e-6,
          "[%.12g, %.12g, %.12g]" % tuple(cd))

    max_err = 0.0
    for i in range(clip.n - 1):
        pos, rot, sph, rev = clip.sample_pose(clip.start[i])
        f = clip.frames[i]
        errs = [abs(a - b) for a, b in zip(pos, f["root_pos"])]
        errs += [abs(a - b) for a, b in zip(rot, f["root_rot"])]
        for n in SPH_NAMES:
            errs += [abs(a - b) for a, b in zip(sph[n], f["sph"][n])]
        errs += [abs(rev[n] - f["rev"][n]) for n in REV_NAMES]
        max_err = max(max_err, max(errs))
    check("sampling at frame start times (frames 0..37) returns the frame exactly",
          max_err == 0.0, "max |diff| = %.3g" % max_err)
    # t = duration wraps to frame 0 of cycle 1: root = frame0 + delta ~ last frame root
    pos, _, _, _ = clip.sample_pose(clip.duration)
    e = max(abs(a - b) for a, b in zip(pos, clip.frames[-1]["root_pos"]))
    check("sample(duration) root = last frame root", e < 1e-12, "max |diff| = %.3g" % e)
    e = max(abs(a - b) for a, b in zip(clip.sample_pose(-0.25)[0],
                                        [p - q for p, q in zip(clip.sample_pose(
                                            clip.duration - 0.25)[0], cd)]))
    check("sample(-0.25) = sample(dur-0.25) - cycle_delta", e < 1e-12, "max |diff| = %.3g" % e)

    # constant column through the filter stays constant
    for cval in (0.0, 0.7, -3.25):
        y = butterworth([cval] * clip.n, 1.0 / clip.dt[0], CUTOFF_HZ)
        e = max(abs(v - cval) for v in y)
        check("filter keeps constant %g constant" % cval, e < 1e-12, "max |diff| = %.3g" % e)
    # neck is the identity in every frame -> its velocity column is constant zero
    neck_cols = [6 + 3 * 1 + k for k in range(3)]  # chest occupies 6..8, neck 9..11
    e = max(abs(v[c]) for v in clip.vel for c in neck_cols)
    er = max(abs(v[c]) for v in clip.raw_vel for c in neck_cols)
    check("constant (neck) velocity columns stay constant after filtering", e == er,
          "max |raw| = %.3g, max |filtered| = %.3g" % (er, e))
    # DC gain of one pass: a+b+c+d+e = 1
    # velocity of root x ~ 0.98 m/s on average
    mean_vx = sum(v[0] for v in clip.vel[:-1]) / (clip.n - 1)
    check("mean filtered root vx ~ cycle_delta/duration", abs(mean_vx - cd[0] / clip.duration) < 0.05,
          "%.6g vs %.6g" % (mean_vx, cd[0] / clip.duration))

    text = json.dumps(doc, indent=1, allow_nan=False) + "\n"
    if out_path == "-":
        sys.stdout.write(text)
    else:
        os.makedirs(os.path.dirname(os.path.abspath(out_path)), exist_ok=True)
        with open(out_path, "w") as f:
            f.write(text)
        print("wrote " + out_path, file=sys.stderr)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
