#!/usr/bin/python3
"""toehold-sim against the lockstep DDS stack: the same scenario run both
ways gives the same metrics.json (apart from wall-clock fields) and the same
samples, field by field, on every per-tick topic (apart from the
controller's own compute time).

    test_sim.py StairsPaperPipeline

Both in the pipelined lockstep (toehold-plant and toehold-controller
--pipeline, toehold-sim --pipeline): one tick of actuation delay, still
deterministic, the climb still complete. walk_flat and stairs_paper in the
default lockstep are compared in test_walking.py's WalkFlat and
StairsPaper, beside their bounds (testkit.assert_sim_matches).
"""
import os
import sys
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import testkit  # noqa: E402
from test_walking import CLIMB_STEPS, run_scenario  # noqa: E402


class SimMatchesStack(unittest.TestCase):
    def check(self, scenario, pipeline=False):
        dds, dds_run = run_scenario(self, scenario, plots=False, sets=["pipeline=--pipeline"] if pipeline else [])
        testkit.assert_sim_matches(self, scenario, dds, dds_run, args=["--pipeline"] if pipeline else [])
        return dds

    def test_stairs_paper_pipeline(self):
        m = self.check("stairs_paper", pipeline=True)
        self.assertFalse(m["fell"])
        self.assertEqual(m["steps_completed"], CLIMB_STEPS)
        # The paper's bounds in this mode too (issue 16): one tick of
        # actuation delay, the controller predicting the state a tick ahead.
        for key, bound in (("touchdown_error_mm_mean", 3.0), ("icp_error_at_single_support_mm_mean", 2.5),
                           ("com_height_error_max_m", 0.01), ("seconds_per_10_steps", 7.9)):
            print(f"pipelined {key} = {m[key]} (the paper's {bound})", flush=True)
            self.assertLessEqual(m[key], bound, m)
        self.assertGreaterEqual(m["toe_only_stance_fraction"], 0.99, m)


if __name__ == "__main__":
    testkit.main(SimMatchesStack, {"StairsPaperPipeline": "test_stairs_paper_pipeline"})
