#!/usr/bin/python3
"""Sagittal-plane clearance of the legs on stairs, for the end of a transfer
state (both feet on their toes just past the nosings, the leading foot one
step up): which hip positions let both legs reach their feet with the knees
forward AND keep the shin and thigh collision capsules (the plant's, the
URDF's <collision> capsules: shin radius 0.045 m, thigh 0.06 m, shortened
at the joints) off the stairs.

    deploy/analysis/stair_clearance.py [--tread 0.15] [--rise 0.35] [--margin 0.02]

Link lengths and foot geometry come from the URDF (model/urdf/toehold.urdf).
Prints the counts of sampled configurations (hip x/z relative to the leading
toe, leading and trailing foot pitch) that are out of reach, blocked by each
link, and clear, plus the clear ones' range. Exit status 0.
"""
import argparse
import json
import os
import xml.etree.ElementTree as ET

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def urdf_geometry(path):
    root = ET.parse(path).getroot()
    origin = {}
    for j in root.findall("joint"):
        o = j.find("origin")
        xyz = np.array([float(v) for v in o.get("xyz").split()]) if o is not None else np.zeros(3)
        origin[j.get("name")] = xyz
    thigh = abs(origin["l_knee"][2])
    shin = abs(origin["l_ankle_pitch"][2])
    # Sole and toe frames are fixed joints on the foot: toe ahead of the ankle, ankle above the sole.
    sole = next(v for k, v in origin.items() if k.startswith("l_sole"))
    toe = next(v for k, v in origin.items() if k.startswith("l_toe_left"))
    return thigh, shin, toe[0] - sole[0], -sole[2]


def link_capsule(root, link):
    """(radius, cylinder length, centre below the link's joint) of a link's <collision> capsule in the URDF
    (root: its parsed element): its <cylinder>, the two <sphere> caps on its ends making it a capsule."""
    for c in (c for el in root.findall("link") if el.get("name") == link for c in el.findall("collision")):
        cyl, o = c.find("geometry/cylinder"), c.find("origin")
        if cyl is not None:
            centre = [float(v) for v in o.get("xyz").split()] if o is not None else [0.0, 0.0, 0.0]
            return float(cyl.get("radius")), float(cyl.get("length")), -centre[2]
    raise ValueError(f"the URDF has no collision capsule on link '{link}'")


def urdf_capsules(path):
    """{"shin": (radius, cylinder length, centre), "thigh": ...}: the left leg's capsules (the legs mirror)."""
    root = ET.parse(path).getroot()
    try:
        return {part: link_capsule(root, f"l_{part}") for part in ("shin", "thigh")}
    except ValueError as e:
        raise SystemExit(f"{path}: {e}")


def stair_distance(p, tread, rise):
    """Distance from p = (x, z) to the staircase (leading step: x >= 0, z <= 0; step j: x >= j tread, z <= j rise)."""
    best = np.inf
    for j in range(-3, 4):
        dx = max(j * tread - p[0], 0.0)
        dz = max(p[1] - j * rise, 0.0)
        best = min(best, np.hypot(dx, dz))
    return best


def capsule_clear(a, b, capsule, tread, rise):
    radius, cylinder, _ = capsule
    length = np.linalg.norm(b - a)
    inset = 0.5 * (length - cylinder)  # the capsule's cylinder, centred on the link, ends clear of the joints
    if length <= 2 * inset:
        return True
    u = (b - a) / length
    for s in np.linspace(inset, length - inset, 24):
        if stair_distance(a + u * s, tread, rise) < radius:
            return False
    return True


def knee(hip, ankle, thigh, shin):
    d = np.linalg.norm(ankle - hip)
    if d > thigh + shin - 1e-3 or d < abs(thigh - shin) + 1e-3:
        return None
    u = (ankle - hip) / d
    a = np.arccos(np.clip((thigh ** 2 + d ** 2 - shin ** 2) / (2 * thigh * d), -1, 1))
    c, s = np.cos(a), np.sin(a)
    k1 = hip + thigh * np.array([c * u[0] - s * u[1], s * u[0] + c * u[1]])
    k2 = hip + thigh * np.array([c * u[0] + s * u[1], -s * u[0] + c * u[1]])
    return k1 if k1[0] > k2[0] else k2  # the knee bends forward


def ankle_of(toe, pitch, toe_ahead, ankle_height):
    # Foot pitched toes-down by `pitch` about its toe line.
    return toe + np.array([-toe_ahead * np.cos(pitch) + ankle_height * np.sin(pitch),
                           toe_ahead * np.sin(pitch) + ankle_height * np.cos(pitch)])


def scan(thigh, shin, toe_ahead, ankle_height, tread, rise, margin, hip_x, hip_z, pitch_l, pitch_t, capsules):
    counts = {"out_of_reach": 0, "leading_shin": 0, "leading_thigh": 0, "trailing_shin": 0, "trailing_thigh": 0, "clear": 0}
    clear = []
    toe_l = np.array([margin, 0.0])
    toe_t = np.array([margin - tread, -rise])
    for pl in pitch_l:
        ank_l = ankle_of(toe_l, pl, toe_ahead, ankle_height)
        for pt in pitch_t:
            ank_t = ankle_of(toe_t, pt, toe_ahead, ankle_height)
            for hx in hip_x:
                for hz in hip_z:
                    hip = np.array([hx, hz])
                    kl, kt = knee(hip, ank_l, thigh, shin), knee(hip, ank_t, thigh, shin)
                    if kl is None or kt is None:
                        counts["out_of_reach"] += 1
                    elif not capsule_clear(ank_l, kl, capsules["shin"], tread, rise):
                        counts["leading_shin"] += 1
                    elif not capsule_clear(kl, hip, capsules["thigh"], tread, rise):
                        counts["leading_thigh"] += 1
                    elif not capsule_clear(ank_t, kt, capsules["shin"], tread, rise):
                        counts["trailing_shin"] += 1
                    elif not capsule_clear(kt, hip, capsules["thigh"], tread, rise):
                        counts["trailing_thigh"] += 1
                    else:
                        counts["clear"] += 1
                        clear.append((hx, hz, pl, pt))
    return counts, clear


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--urdf", default=os.path.join(ROOT, "model", "urdf", "toehold.urdf"))
    p.add_argument("--tread", type=float, default=0.15)
    p.add_argument("--rise", type=float, default=0.35)
    p.add_argument("--margin", type=float, default=0.02, help="toes past the nosing, m")
    a = p.parse_args()
    thigh, shin, toe_ahead, ankle_height = urdf_geometry(a.urdf)
    pitch = np.linspace(-0.3, 1.0, 14)  # rad, within the ankle pitch range
    hip_z = np.linspace(0.4, 1.1, 36)
    out = {"thigh": thigh, "shin": shin, "toe_ahead_of_ankle": toe_ahead, "ankle_height": ankle_height,
           "tread": a.tread, "rise": a.rise, "margin": a.margin}
    capsules = urdf_capsules(a.urdf)
    for label, hip_x in (("hip_within_0.15m_of_the_leading_toe", np.linspace(-0.15, 0.05, 9)),
                         ("hip_0.2_to_0.45m_behind_the_leading_toe", np.linspace(-0.45, -0.2, 11))):
        counts, clear = scan(thigh, shin, toe_ahead, ankle_height, a.tread, a.rise, a.margin, hip_x, hip_z, pitch, pitch,
                             capsules)
        entry = dict(counts)
        if clear:
            c = np.array(clear)
            entry["clear_hip_height_above_toe_m"] = [float(c[:, 1].min()), float(c[:, 1].max())]
            entry["clear_hip_x_m"] = [float(c[:, 0].min()), float(c[:, 0].max())]
        out[label] = entry
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
