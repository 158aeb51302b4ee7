#!/usr/bin/python3
"""deploy/analysis/leg_clearance.py against the ODE plant's own collisions:
the leg capsules' clearance to the stairs, rebuilt from the recording (true
foot poses, encoder angles, the URDF), is at most 0.5 mm wherever the plant
reports that link touching the stairs, and at least -0.5 mm wherever it
reports no non-foot contact at all. The run is one that scrapes: the 25 cm
tread / 30 cm rise staircase, every link colliding, outside what climbs (a
shin meets the next riser and the robot falls at its third footstep). Until
2026-12-24 it was 30/30 with the first transfer paced by the CoP and the IMU
integrated at its own point; with the tilt and yaw loops on the robot's own
composite inertia that climbs clean.

    test_leg_clearance.py Plant
"""
import os
import shutil
import sys
import tempfile
import unittest

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import testkit  # noqa: E402

sys.path.insert(0, os.path.join(testkit.ROOT, "deploy", "analysis"))
import analyze as A  # noqa: E402
import leg_clearance as L  # noqa: E402

AGREEMENT = 0.5e-3  # m
TREAD, RISE = 0.25, 0.30


class LegClearance(unittest.TestCase):
    def test_agrees_with_the_plants_contacts(self):
        os.environ["TOEHOLD_BAG"] = os.path.join(testkit.BIN, "toehold-bag")
        m, run = testkit.run_sim(self, "stairs_steep",
                                 [f"world.stairs.tread={TREAD}", f"world.stairs.rise={RISE}"])
        try:
            rec = os.path.join(run, "recording.mcap")
            with tempfile.TemporaryDirectory() as tmp:
                gt = A.by_tick(A.load_topic(rec, "ground_truth", tmp))
                rs = A.by_tick(A.load_topic(rec, "robot_state", tmp))
            clearance = L.clearances(gt, rs, (TREAD, RISE, 0.20, 10))
            t = gt["header.stamp_ns"] * 1e-9
            before = t < (m["fall_time_s"] if m["fell"] else np.inf)
            bits = gt["non_foot_contact_links"].astype(np.int64)
            names = A.body_names()
            touching = 0
            for link, d in clearance.items():
                inside = (((bits >> names.index(link)) & 1) == 1) & before
                touching += int(inside.sum())
                if inside.any():
                    self.assertLessEqual(float(d[inside].max()), AGREEMENT, f"{link}: the plant says it touches")
                free = (bits == 0) & before
                self.assertGreaterEqual(float(d[free].min()), -AGREEMENT, f"{link}: the plant says nothing touches")
            # The case is one that scrapes: the cross-check has contacts to compare.
            self.assertGreater(touching, 10, m)
            phases, overall = L.by_phase(rec, (TREAD, RISE, 0.20, 10))
            self.assertTrue(phases)
            self.assertLessEqual(min(overall.values()), 0.0, overall)
        finally:
            shutil.rmtree(run, ignore_errors=True)


if __name__ == "__main__":
    testkit.main(LegClearance, {"Plant": "test_agrees_with_the_plants_contacts"})
