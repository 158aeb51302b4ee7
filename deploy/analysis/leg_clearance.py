#!/usr/bin/python3
"""How close the legs came to the stairs in a run: per walking phase, the
smallest distance (m) between each shin and thigh collision capsule and the
staircase, from the recording alone. A climb with no non-foot contact may
still have passed a riser by a fraction of a millimetre; this says by how much.

    deploy/analysis/leg_clearance.py RECORDING --tread T --rise R [--start-x 0.20] [--count 10] [--json]

Each leg is rebuilt upward from its true foot pose (ground_truth) through
the encoders' ankle roll, ankle pitch and knee angles (robot_state): the
ankle above the sole, the knee a shin above it, the hip a thigh above that
(lengths and the sole offset from the URDF). Capsules as the plant's
(model/src/collision.cpp: shin radius 0.045 m, thigh 0.06 m, each 3 cm
shorter than its link, centred on it). The distance is taken in the
sagittal plane (x, z) against the staircase of the scenario's world.stairs
(steps as wide as the robot's stance: every staircase scenario's are 1.5 m).
Negative: the capsule is inside a step by that much. Prints one line per
phase (state, time span, each link's minimum and when), or with --json the
same as a list and each link's minimum over the whole run. Exit status 0,
or 2 on a missing or unreadable recording.
"""
import argparse
import json
import os
import sys
import tempfile

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import analyze as A  # noqa: E402
import stair_clearance  # noqa: E402

SEARCH_STEPS = 40         # ternary-search steps along each capsule axis (exact to 1e-7 of its length)


def leg_geometry(urdf=None):
    """(thigh length, shin length, ankle above sole) from the URDF, the left leg's (the legs are mirror images)."""
    root, _ = A.moving_joints(urdf)
    origin = {}
    for j in root.findall("joint"):
        o = j.find("origin")
        origin[j.get("name")] = np.array([float(v) for v in o.get("xyz").split()]) if o is not None else np.zeros(3)
    sole = next(v for k, v in origin.items() if k.startswith("l_sole"))
    return abs(origin["l_knee"][2]), abs(origin["l_ankle_pitch"][2]), -sole[2]


def link_capsule(link, urdf=None):
    """(radius, cylinder length, centre below the link's joint) of the link's <collision> capsule in the URDF."""
    root, _ = A.moving_joints(urdf)
    try:
        return stair_clearance.link_capsule(root, link)
    except ValueError as e:
        raise A.AnalysisError(str(e))


def quat_to_matrix(w, x, y, z):
    """(N,) quaternion components -> (N, 3, 3) rotation matrices."""
    return np.stack([np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
                     np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
                     np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1)], -2)


def rot(axis, a):
    """(N,) angles -> (N, 3, 3) rotations about the x or y axis."""
    c, s, o, i = np.cos(a), np.sin(a), np.zeros_like(a), np.ones_like(a)
    if axis == "x":
        rows = [[i, o, o], [o, c, -s], [o, s, c]]
    else:
        rows = [[c, o, s], [o, i, o], [-s, o, c]]
    return np.stack([np.stack(r, -1) for r in rows], -2)


def quadrants(tread, rise, start_x, count):
    """The staircase as convex pieces (x0, z_top): the ground (x0 = -inf, z <= 0) and step j = 1..count
    (x >= start_x + (j - 1) tread, z <= j rise; the last one runs on as the top landing)."""
    return [(-np.inf, 0.0)] + [(start_x + (j - 1) * tread, j * rise) for j in range(1, count + 1)]


def quadrant_distance(x, z, x0, z_top):
    return np.hypot(np.maximum(x0 - x, 0.0), np.maximum(z - z_top, 0.0))


def capsule_clearance(a, b, capsule, stairs):
    """(N,) clearance of the capsules on segments a -> b ((N, 3) each) from the link's joint a, capsule =
    link_capsule(): the distance to each convex piece is convex along the axis, so a ternary search finds
    its minimum."""
    radius, cylinder, centre = capsule
    length = np.linalg.norm(b - a, axis=1)
    u = (b - a) / length[:, None]
    half = np.full(len(a), 0.5 * cylinder)
    mid = a + u * centre

    def at(s, piece):
        p = mid + u * (s * half)[:, None]
        return quadrant_distance(p[:, 0], p[:, 2], *piece)

    best = np.full(len(a), np.inf)
    for piece in quadrants(*stairs):
        lo, hi = np.full(len(a), -1.0), np.full(len(a), 1.0)
        for _ in range(SEARCH_STEPS):
            m1, m2 = lo + (hi - lo) / 3, hi - (hi - lo) / 3
            left = at(m1, piece) <= at(m2, piece)
            hi = np.where(left, m2, hi)
            lo = np.where(left, lo, m1)
        best = np.minimum(best, np.minimum(at(0.5 * (lo + hi), piece), np.minimum(at(-np.ones(len(a)), piece),
                                                                                   at(np.ones(len(a)), piece))))
    return best - radius


def clearances(gt, rs, stairs, urdf=None):
    """{link: (N,) clearance} for the ground_truth ticks (robot_state aligned to them)."""
    thigh, shin, ankle_height = leg_geometry(urdf)
    capsules = {link: link_capsule(f"l_{link}", urdf) for link in ("shin", "thigh")}  # the legs mirror
    names = [n for n, _, _ in A.joint_limits(urdf)]
    ri, ok = A.align(gt["header.tick"], rs)
    if not np.all(ok):
        raise A.AnalysisError("robot_state lacks ticks that ground_truth has")
    out = {}
    for f, side in enumerate("lr"):
        R = quat_to_matrix(*(gt[f"feet[{f}].orientation.{k}"] for k in "wxyz"))
        sole = A.vec(gt, f"feet[{f}].position")
        ankle = sole + R @ np.array([0.0, 0.0, ankle_height])
        q = {j: rs[f"q[{names.index(f'{side}_{j}')}]"][ri] for j in ("ankle_roll", "ankle_pitch", "knee")}
        # foot = shin Ry(ankle pitch) Rx(ankle roll): the shin's frame back from the foot's.
        R_shin = R @ np.swapaxes(rot("x", q["ankle_roll"]), 1, 2) @ np.swapaxes(rot("y", q["ankle_pitch"]), 1, 2)
        knee = ankle + R_shin @ np.array([0.0, 0.0, shin])
        R_thigh = R_shin @ np.swapaxes(rot("y", q["knee"]), 1, 2)
        hip = knee + R_thigh @ np.array([0.0, 0.0, thigh])
        out[f"{side}_shin"] = capsule_clearance(knee, ankle, capsules["shin"], stairs)
        out[f"{side}_thigh"] = capsule_clearance(hip, knee, capsules["thigh"], stairs)
    return out


def by_phase(recording, stairs):
    """[{state, start_s, end_s, <link>: min clearance m, <link>_at_s: when}] over the walk, and the overall minimum."""
    with tempfile.TemporaryDirectory() as tmp:
        gt = A.by_tick(A.load_topic(recording, "ground_truth", tmp))
        rs = A.by_tick(A.load_topic(recording, "robot_state", tmp))
        ref = A.by_tick(A.load_topic(recording, "planner_reference", tmp))
    c = clearances(gt, rs, stairs)
    t = gt["header.stamp_ns"] * 1e-9
    fi, ok = A.align(gt["header.tick"], ref)
    state = np.where(ok, ref["state"][fi].astype(int), -1)
    edges = np.r_[0, np.nonzero(np.diff(state))[0] + 1, len(state)]
    phases = []
    for a, b in zip(edges[:-1], edges[1:]):
        if state[a] not in (A.STATES["WALKING_TRANSFER"], A.STATES["WALKING_SINGLE_SUPPORT"]):
            continue
        row = {"state": A.STATE_NAMES[state[a]], "start_s": round(float(t[a]), 4), "end_s": round(float(t[b - 1]), 4)}
        for link, d in c.items():
            k = a + int(np.argmin(d[a:b]))
            row[link] = round(float(d[k]), 5)
            row[f"{link}_at_s"] = round(float(t[k]), 4)
        phases.append(row)
    overall = {link: min((p[link] for p in phases), default=None) for link in c}
    return phases, overall


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("recording")
    p.add_argument("--tread", type=float, required=True)
    p.add_argument("--rise", type=float, required=True)
    p.add_argument("--start-x", type=float, default=0.20)
    p.add_argument("--count", type=int, default=10)
    p.add_argument("--json", action="store_true")
    a = p.parse_args()
    if not os.path.isfile(a.recording):
        print(f"leg_clearance: expected a recording at {a.recording}, found none", file=sys.stderr)
        sys.exit(2)
    try:
        phases, overall = by_phase(a.recording, (a.tread, a.rise, a.start_x, a.count))
    except (A.AnalysisError, KeyError) as e:
        print(f"leg_clearance: {a.recording}: {e}", file=sys.stderr)
        sys.exit(2)
    if a.json:
        print(json.dumps({"phases": phases, "min_m": overall}))
        return
    for r in phases:
        links = " ".join(f"{k}={1e3 * r[k]:6.1f} mm@{r[k + '_at_s']:.3f}" for k in overall)
        print(f"{r['start_s']:7.3f}-{r['end_s']:7.3f} {r['state']:14s} {links}")
    print("min " + " ".join(f"{k}={1e3 * v:.1f} mm" for k, v in overall.items() if v is not None))


if __name__ == "__main__":
    main()
