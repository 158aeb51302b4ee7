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
import json
import os
import subprocess
import sys
import tempfile
import unittest

ROOT = os.environ["TOEHOLD_SOURCE_DIR"]
BIN = os.environ["TOEHOLD_BIN_DIR"]


def run_sim(test, scenario, sets):
    run = tempfile.mkdtemp(prefix=f"toehold-envelope-{scenario}-")
    cmd = [os.path.join(BIN, "toehold-sim"), "--scenario", scenario, "-o", os.path.join(run, "recording.mcap"),
           "--log-level", "error"]
    for s in sets:
        cmd += ["--set", s]
    sim = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=300)
    test.assertEqual(sim.returncode, 0, sim.stdout[-4000:])
    env = dict(os.environ, TOEHOLD_BAG=os.path.join(BIN, "toehold-bag"))
    a = subprocess.run([os.path.join(ROOT, "deploy", "analyze"), run, "--scenario", scenario, "--quiet", "--no-plots"],
                       stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env, timeout=240)
    test.assertEqual(a.returncode, 0, a.stdout)
    with open(os.path.join(run, "metrics.json")) as f:
        m = json.load(f)
    os.remove(os.path.join(run, "recording.mcap"))
    print(f"{scenario} {' '.join(sets)}: {json.dumps(m)}", flush=True)
    return m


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
                    m = run_sim(self, "walk_flat", [f"walking.step_length={length}", f"walking.swing_time={swing}"])
                    what = f"step {length} m, swing {swing} s: {m}"
                    self.check_walked(m, what)
                    self.assertLessEqual(m["com_height_error_max_m"], 0.01, what)
                    if length <= 0.30:
                        self.assertLessEqual(m["touchdown_error_mm_mean"], 3.0, what)

    def test_stairs(self):
        for tread, rise in ((0.20, 0.15), (0.20, 0.20), (0.25, 0.15), (0.30, 0.15), (0.30, 0.20)):
            with self.subTest(tread=tread, rise=rise):
                m = run_sim(self, "stairs_steep", [f"world.stairs.tread={tread}", f"world.stairs.rise={rise}"])
                what = f"tread {tread} m, rise {rise} m: {m}"
                self.check_walked(m, what)
                self.assertLessEqual(m["com_height_error_max_m"], 0.01, what)
                self.assertGreaterEqual(m["toe_only_stance_fraction"], 0.99, what)
                self.assertLessEqual(m["non_foot_penetration_max_mm"], 0.0, what)


if __name__ == "__main__":
    which = {"Flat": "test_flat", "Stairs": "test_stairs"}
    if len(sys.argv) != 2 or sys.argv[1] not in which:
        print(f"usage: {sys.argv[0]} {' | '.join(which)}", file=sys.stderr)
        sys.exit(2)
    suite = unittest.TestSuite([GaitEnvelope(which[sys.argv[1]])])
    sys.exit(0 if unittest.TextTestRunner(verbosity=2).run(suite).wasSuccessful() else 1)
