#!/usr/bin/python3
"""The gait off its tuned point, on toehold-sim (the DDS stack's run, in one
process: sim_matches_stack): the scenario's walking section unchanged but
for the varied key, metrics from the recording (deploy/analyze).

    test_gait_envelope.py Flat | Stairs

Flat: step lengths 0.15-0.35 m and swing times 0.35-0.6 s (the corners and
the middle) walk ten steps with walk_flat's bounds; up to 0.30 m the
touchdown error stays within the paper's 3 mm. Stairs: the staircases of
the rise x tread map that climb today (README, deploy/sweep), every link
colliding: ten steps, no fall, no non-foot contact, on the toes.
"""
import os
import sys
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import testkit  # noqa: E402


class GaitEnvelope(unittest.TestCase):
    def check_walked(self, m, what):
        self.assertFalse(m["fell"], what)
        self.assertEqual(m["steps_completed"], m["steps_planned"], what)
        self.assertEqual(m["steps_planned"], 10, what)
        self.assertEqual(m["non_foot_contacts"], 0, what)
        self.assertEqual(m["missed_ticks"], 0, what)

    def test_flat(self):
        for length in (0.15, 0.25, 0.30, 0.35):
            for swing in (0.35, 0.60):
                with self.subTest(step_length=length, swing_time=swing):
                    m, _ = testkit.run_sim(self, "walk_flat", [f"walking.step_length={length}", f"walking.swing_time={swing}"],
                                           keep_recording=False)
                    what = f"step {length} m, swing {swing} s: {m}"
                    self.check_walked(m, what)
                    self.assertLessEqual(m["com_height_error_max_m"], 0.01, what)
                    if length <= 0.30:
                        self.assertLessEqual(m["touchdown_error_mm_mean"], 3.0, what)

    def test_stairs(self):
        for tread, rise in ((0.20, 0.15), (0.20, 0.20), (0.25, 0.15), (0.30, 0.15), (0.30, 0.20)):
            with self.subTest(tread=tread, rise=rise):
                m, _ = testkit.run_sim(self, "stairs_steep", [f"world.stairs.tread={tread}", f"world.stairs.rise={rise}"],
                                       keep_recording=False)
                what = f"tread {tread} m, rise {rise} m: {m}"
                self.check_walked(m, what)
                self.assertLessEqual(m["com_height_error_max_m"], 0.01, what)
                self.assertGreaterEqual(m["toe_only_stance_fraction"], 0.99, what)
                self.assertLessEqual(m["non_foot_penetration_max_mm"], 0.0, what)


if __name__ == "__main__":
    testkit.main(GaitEnvelope, {"Flat": "test_flat", "Stairs": "test_stairs"})
