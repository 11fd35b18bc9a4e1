#!/usr/bin/env python3
"""Checks a BVH take with an independent reader: bvhio (PyPI) parses it and computes every
joint's world position with its own forward kinematics; they are compared with the joint
positions `trainer export --joint-positions FILE.json` wrote straight from the simulation.

Usage: .venv/bin/python scripts/check-bvh.py TAKE.bvh POSITIONS.json [--units m|cm] [--tol-mm X]
Prints the largest error (mm) and exits 1 when it is above the tolerance (default 1 mm).
Set up with scripts/setup-bvhio.sh.
"""
import argparse
import json
import sys

import bvhio


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("bvh")
    ap.add_argument("positions")
    ap.add_argument("--units", choices=["m", "cm"], default="m")
    ap.add_argument("--tol-mm", type=float, default=1.0)
    args = ap.parse_args()
    per_m = 100.0 if args.units == "cm" else 1.0
    with open(args.positions) as f:
        want = json.load(f)
    names = want["joints"]
    frames = want["frames"]
    root = bvhio.readAsHierarchy(args.bvh)
    worst = 0.0
    checked = 0
    for i, expected in enumerate(frames):
        pose = root.loadPose(i)
        world = {joint.Name: joint.PositionWorld for (joint, _, _) in pose.layout()}
        missing = [n for n in names if n not in world]
        if missing:
            print(f"check-bvh: {args.bvh}: no joint(s) {', '.join(missing)}", file=sys.stderr)
            return 1
        for name, p in zip(names, expected):
            q = world[name]
            d = sum((q[k] / per_m - p[k]) ** 2 for k in range(3)) ** 0.5
            worst = max(worst, d)
            checked += 1
    print(f"check-bvh: bvhio read {len(frames)} frames, {checked} joint positions; "
          f"largest error {1000.0 * worst:.4f} mm (tolerance {args.tol_mm} mm)")
    return 0 if 1000.0 * worst <= args.tol_mm else 1


if __name__ == "__main__":
    sys.exit(main())
