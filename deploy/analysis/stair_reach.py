#!/usr/bin/python3
"""Sagittal reach of the pitch-line climb (walking.height_profile: pitch_line):
for a staircase, which CoM height above the toe line (walking.com_height),
landing pitch (walking.swing_pitch) and trailing pitch
(walking.trailing_pitch) keep both legs inside their joint limits at the two
critical instants of a regular step, with the pelvis upright and the hip
where it sits below the CoM when standing:
  - lift-off: the CoM 2 cm behind the stance toe; trailing foot one step
    down on its toes at trailing_pitch (its knee nearly stretched);
  - touchdown: the CoM 45 % of a tread past the stance toe; the landing foot
    one step up at swing_pitch (its knee deeply bent, its ankle at the
    dorsiflexion limit when the foot is flat);
  - mid-swing: the CoM 25 % of a tread past the stance toe, the swing toe
    `--clearance` above the next step's nosing at swing_pitch (the swing
    leg folded tightest: the knee's upper limit binds first).

    deploy/analysis/stair_reach.py [--tread 0.15] [--rise 0.35] [--clearance 0.04]
                                   [--hip-below-com 0.156] [--urdf FILE]

Prints the best settings by the smallest joint-limit margin (rad) and the
joint angles of the best. Link lengths, foot geometry and the leg joints'
limits come from the URDF. Exit status 0.
"""
import argparse
import math
import os
import xml.etree.ElementTree as ET

from stair_clearance import ROOT, urdf_geometry

HIP_BELOW_COM = (0.028, 0.156)  # m: hip joint behind / below the CoM standing (walk_flat's ground truth)


def limits(path):
    root = ET.parse(path).getroot()
    out = {}
    for j in root.findall("joint"):
        if j.get("name") in ("l_hip_pitch", "l_knee", "l_ankle_pitch"):
            lim = j.find("limit")
            out[j.get("name").split("_", 1)[1]] = (float(lim.get("lower")), float(lim.get("upper")))
    return out


def leg(hip, toe, pitch, g):
    thigh, shin, toe_ahead, ankle_height = g
    ankle = (toe[0] - toe_ahead * math.cos(pitch) + ankle_height * math.sin(pitch),
             toe[1] + toe_ahead * math.sin(pitch) + ankle_height * math.cos(pitch))
    dx, dz = ankle[0] - hip[0], hip[1] - ankle[1]
    d = math.hypot(dx, dz)
    if d >= thigh + shin or d <= abs(thigh - shin):
        return None
    knee = math.pi - math.acos((thigh ** 2 + shin ** 2 - d ** 2) / (2 * thigh * shin))
    a = math.atan2(dx, dz)
    at_hip = math.acos((thigh ** 2 + d ** 2 - shin ** 2) / (2 * thigh * d))  # thigh ahead of the hip-ankle line
    hip_pitch = -(a + at_hip)
    return {"hip_pitch": hip_pitch, "knee": knee, "ankle_pitch": pitch - (hip_pitch + knee)}


def margin(j, lim):
    if j is None:
        return -1.0
    return min(min(j[k] - lim[k][0], lim[k][1] - j[k]) for k in lim)


TOE_MARGIN = 0.02  # m: the toes this far past the nosing (walking.toe_margin)


def postures(tread, rise, z_c, trailing, landing, g, clearance, hip_below=HIP_BELOW_COM):
    slope = rise / tread
    com_lift, com_touch = (-0.02, z_c - slope * 0.02), (0.45 * tread, z_c + slope * 0.45 * tread)
    com_swing = (0.25 * tread, z_c + slope * 0.25 * tread)
    hip = lambda c: (c[0] - hip_below[0], c[1] - hip_below[1])
    return {
        "lift-off trailing": leg(hip(com_lift), (-tread, -rise), trailing, g),
        "lift-off stance": leg(hip(com_lift), (0.0, 0.0), 0.7 * landing + 0.3 * trailing, g),
        "touchdown landing": leg(hip(com_touch), (tread, rise), landing, g),
        "touchdown stance": leg(hip(com_touch), (0.0, 0.0), 0.8 * trailing + 0.2 * landing, g),
        "mid-swing swing": leg(hip(com_swing), (tread - TOE_MARGIN, rise + clearance), landing, g),
    }


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--tread", type=float, default=0.15)
    p.add_argument("--rise", type=float, default=0.35)
    p.add_argument("--clearance", type=float, default=0.04, help="m, swing toe above the next nosing (walking.swing_clearance)")
    p.add_argument("--hip-below-com", type=float, default=HIP_BELOW_COM[1],
                   help="m, hip joints below the CoM (walk_flat: 0.156; climbing stairs_paper: about 0.19)")
    p.add_argument("--urdf", default=os.path.join(ROOT, "model", "urdf", "toehold.urdf"))
    a = p.parse_args()
    g = urdf_geometry(a.urdf)
    raw = limits(a.urdf)
    lim = {"hip_pitch": raw["hip_pitch"], "knee": raw["knee"], "ankle_pitch": raw["ankle_pitch"]}
    hip_below = (HIP_BELOW_COM[0], a.hip_below_com)
    rows = []
    for i in range(21):
        z_c = 0.6 + 0.025 * i
        for trailing in (0.0, 0.2, 0.4, 0.6, 0.8, 1.0):
            for landing in (-0.4, -0.2, 0.0, 0.2, 0.4, 0.6, 0.8):
                m = min(margin(j, lim) for j in postures(a.tread, a.rise, z_c, trailing, landing, g, a.clearance, hip_below).values())
                rows.append((m, z_c, trailing, landing))
    rows.sort(reverse=True)
    print(f"tread {a.tread} m, rise {a.rise} m: best (smallest joint-limit margin, com_height, trailing_pitch, swing_pitch)")
    for r in rows[:6]:
        print(f"  margin {r[0]:+.2f} rad  com_height {r[1]:.3f}  trailing_pitch {r[2]:.1f}  swing_pitch {r[3]:+.1f}")
    for name, j in postures(a.tread, a.rise, rows[0][1], rows[0][2], rows[0][3], g, a.clearance, hip_below).items():
        print(f"  {name:18s} " + ("out of reach" if j is None else "  ".join(f"{k} {v:+.2f}" for k, v in j.items())))


if __name__ == "__main__":
    main()
