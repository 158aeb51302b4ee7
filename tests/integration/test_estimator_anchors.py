#!/usr/bin/python3
"""The estimator's contact anchors against the ODE plant's ground truth, on
the paper's stairs (toehold-sim, noise-free): a contact point that reloads
near its old anchor keeps it only after a bounce (unloaded at most
EstimatorConfig::flicker_time, 0.1 s), not after a lift. In stairs_paper's
first transfer the left toes are off for 0.13 s while the foot turns about
its heel, and come back 1.5 mm aside; kept, their anchors put the estimated
CoM 0.9-1.3 mm sideways of the true one at every switch to single support
for the rest of the climb. Judged: the estimated CoM's lateral error at
every switch, from the recording (estimator_state against ground_truth),
with the default and with every reload kept (--flicker-time 1e6).

    test_estimator_anchors.py Stairs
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

LATERAL_MAX = 0.5e-3      # m, with the flicker time, at every switch
KEPT_LATERAL_MIN = 0.7e-3  # m, every reload kept: the mean over the switches


def lateral_errors_at_switches(run):
    """The estimated minus the true CoM y (m) at each transfer -> single support switch of a toehold-sim run."""
    rec = os.path.join(run, "recording.mcap")
    tmp = tempfile.mkdtemp()
    try:
        gt, est, ref = (A.by_tick(A.load_topic(rec, t, tmp)) for t in ("ground_truth", "estimator_state",
                                                                        "planner_reference"))
    finally:
        shutil.rmtree(tmp, True)
    gi, _ = A.align(ref["header.tick"], gt)
    ei, _ = A.align(ref["header.tick"], est)
    state = ref["state"].astype(int)
    switches = np.nonzero((state[1:] == 2) & (state[:-1] == 1))[0] + 1
    return est["com.y"][ei][switches] - gt["com.y"][gi][switches]


class EstimatorAnchors(unittest.TestCase):
    def test_stairs(self):
        os.environ["TOEHOLD_BAG"] = os.path.join(testkit.BIN, "toehold-bag")
        runs = testkit.run_sims(self, [("stairs_paper", [], {}), ("stairs_paper", [], {"args": ["--flicker-time", "1e6"]})])
        (m, run), (m_kept, run_kept) = (r.result() for r in runs)
        for r in (run, run_kept):
            self.addCleanup(shutil.rmtree, r, True)
        e, kept = lateral_errors_at_switches(run), lateral_errors_at_switches(run_kept)
        print("lateral CoM estimate error at the switches, mm: flicker time " +
              " ".join(f"{1e3 * x:+.2f}" for x in e) + "; every reload kept " +
              " ".join(f"{1e3 * x:+.2f}" for x in kept), flush=True)
        self.assertEqual(len(e), m["steps_completed"], m)
        self.assertFalse(m["fell"], m)
        self.assertLessEqual(float(np.max(np.abs(e))), LATERAL_MAX)
        self.assertGreaterEqual(float(np.mean(np.abs(kept))), KEPT_LATERAL_MIN, "the case no longer shows the lift")


if __name__ == "__main__":
    testkit.main(EstimatorAnchors, {"Stairs": "test_stairs"})
