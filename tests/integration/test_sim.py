#!/usr/bin/python3
"""toehold-sim against the lockstep DDS stack: the same scenario run both
ways gives the same metrics.json (apart from wall-clock fields) and the same
samples, field by field, on every per-tick topic (apart from the
controller's own compute time).

    test_sim.py WalkFlat | StairsPaper | StairsPaperPipeline

StairsPaperPipeline: both in the pipelined lockstep (toehold-plant and
toehold-controller --pipeline, toehold-sim --pipeline): one tick of
actuation delay, still deterministic, the climb still complete.
"""
import csv
import json
import os
import subprocess
import sys
import tempfile
import unittest

ROOT = os.environ["TOEHOLD_SOURCE_DIR"]
BIN = os.environ["TOEHOLD_BIN_DIR"]
sys.path.insert(0, os.path.join(ROOT, "deploy", "analysis"))
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import analyze  # noqa: E402
import testkit  # noqa: E402
from test_walking import CLIMB_STEPS, run_scenario  # noqa: E402

# Per-tick topics and the columns that are the wall clock, not the run.
TOPICS = {"robot_state": (), "ground_truth": (), "estimator_state": (), "planner_reference": (),
          "joint_command": (), "controller_diagnostics": ("compute_time_us",)}
TRANSPORT_COLUMNS = ("log_time_ns", "publish_time_ns")


def samples_by_tick(test, recording, topic, ignore, tmp):
    """{tick: set of rows} with the transport's and the wall clock's columns left out."""
    out = os.path.join(tmp, topic + ".csv")
    r = subprocess.run([os.path.join(BIN, "toehold-bag"), "export", recording, "--topic", "toehold/" + topic, "-o", out],
                       stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=240)
    test.assertEqual(r.returncode, 0, r.stdout)
    with open(out) as f:
        rows = list(csv.reader(f))
    header = rows[0]
    for c in ignore:
        test.assertIn(c, header, f"{topic}: no column {c}")
    keep = [i for i, c in enumerate(header) if c not in TRANSPORT_COLUMNS and c not in ignore]
    tick = header.index("header.tick")
    by_tick = {}
    for row in rows[1:]:
        by_tick.setdefault(int(row[tick]), set()).add(tuple(row[i] for i in keep))
    os.remove(out)
    return by_tick


class SimMatchesStack(unittest.TestCase):
    def check(self, scenario, pipeline=False):
        dds, dds_run = run_scenario(self, scenario, plots=False, sets=["pipeline=--pipeline"] if pipeline else [])
        sim, sim_run = testkit.run_sim(self, scenario, args=["--pipeline"] if pipeline else [])
        for k in analyze.WALL_CLOCK_KEYS:
            dds.pop(k)
            sim.pop(k)
        self.assertEqual(json.dumps(sim, indent=2), json.dumps(dds, indent=2))
        with tempfile.TemporaryDirectory() as tmp:
            for topic, ignore in TOPICS.items():
                a = samples_by_tick(self, os.path.join(dds_run, "recording.mcap"), topic, ignore, tmp)
                b = samples_by_tick(self, os.path.join(sim_run, "recording.mcap"), topic, ignore, tmp)
                # The DDS stack re-sends a tick's sample to late joiners (the same
                # sample again) and its first samples can precede the recorder's
                # discovery: every tick both have must agree, and the sim has all.
                self.assertTrue(all(len(v) == 1 for v in a.values()), f"{topic}: a tick with two different samples")
                common = sorted(set(a) & set(b))
                self.assertGreater(len(common), 0.99 * len(b), f"{topic}: {len(common)} common ticks of {len(b)}")
                self.assertEqual(sorted(b), list(range(len(b))) if topic in ("robot_state", "ground_truth") else sorted(b))
                differ = [k for k in common if a[k] != b[k]]
                self.assertEqual(differ[:5], [], f"{topic}: {len(differ)} ticks differ, first {differ[:5]}")
                print(f"{scenario} {topic}: {len(common)} ticks field-for-field equal", flush=True)
        return dds

    def test_walk_flat(self):
        self.check("walk_flat")

    def test_stairs_paper(self):
        self.check("stairs_paper")

    def test_stairs_paper_pipeline(self):
        m = self.check("stairs_paper", pipeline=True)
        self.assertFalse(m["fell"])
        self.assertEqual(m["steps_completed"], CLIMB_STEPS)
        # The paper's bounds in this mode, said, not asserted: one tick of
        # actuation delay costs them (see the closing note).
        for key, bound in (("touchdown_error_mm_mean", 3.0), ("icp_error_at_single_support_mm_mean", 2.5),
                           ("com_height_error_max_m", 0.01), ("seconds_per_10_steps", 7.9)):
            print(f"pipelined {key} = {m[key]} ({'within' if m[key] <= bound else 'OVER'} the paper's {bound})", flush=True)


if __name__ == "__main__":
    testkit.main(SimMatchesStack, {"WalkFlat": "test_walk_flat", "StairsPaper": "test_stairs_paper",
                                   "StairsPaperPipeline": "test_stairs_paper_pipeline"})
