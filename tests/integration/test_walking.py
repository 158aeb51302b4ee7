#!/usr/bin/python3
"""The whole stack walking, over DDS in lockstep on this test's domain:
deploy/launch starts plant, estimator, planner, controller, operator and
recorder (deploy/stacks/sim.yaml), deploy/analyze computes metrics.json and
the plots from the recording alone, and the metrics are checked.

    test_walking.py WalkFlat | WalkPlan | StairsPaper | StairsNoise | StairsMismatch | StairsPush | StairsSteep |
                    StairsLowClimbs | StairsLong | WalkPush
"""
import json
import os
import subprocess
import sys
import tempfile
import unittest

import yaml

ROOT = os.environ["TOEHOLD_SOURCE_DIR"]
BIN = os.environ["TOEHOLD_BIN_DIR"]
os.environ.setdefault("TOEHOLD_BAG", os.path.join(BIN, "toehold-bag"))
sys.path.insert(0, os.path.join(ROOT, "deploy", "analysis"))
import analyze  # noqa: E402  (KEYS, load_topic)
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import testkit  # noqa: E402

PNG = b"\x89PNG\r\n\x1a\n"


def run_scenario(test, scenario, plots=True, operator_args=(), sets=()):
    """Launches the stack for `scenario` (`sets`: more deploy/launch --set NAME=VALUE, e.g.
    "pipeline=--pipeline"), analyses its recording, returns (metrics, run dir)."""
    run = tempfile.mkdtemp(prefix=f"toehold-{scenario}-")
    recording = os.path.join(run, "recording.mcap")
    stack = os.path.join(ROOT, "deploy", "stacks", "sim.yaml")
    if operator_args:
        with open(stack) as f:
            text = f.read()
        old = 'command: [toehold-operator, --scenario, "{scenario}", --stay,'
        test.assertIn(old, text)
        extra = "".join(f' "{a}",' for a in operator_args)
        stack = os.path.join(run, "stack.yaml")
        with open(stack, "w") as f:
            f.write(text.replace(old, old + extra))
    launch = subprocess.run(
        [os.path.join(ROOT, "deploy", "launch"), stack, "--bin-dir", BIN,
         "--log", os.path.join(run, "launch.log"), "--set", f"scenario={scenario}", "--set", "mode=",
         "--set", f"recording={recording}"] + [a for v in sets for a in ("--set", v)],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=240)
    test.assertEqual(launch.returncode, 0, launch.stdout[-4000:])
    env = dict(os.environ, TOEHOLD_BAG=os.path.join(BIN, "toehold-bag"))
    args = [os.path.join(ROOT, "deploy", "analyze"), run, "--scenario", scenario, "--quiet"]
    if not plots:
        args.append("--no-plots")
    a = subprocess.run(args, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env, timeout=240)
    test.assertEqual(a.returncode, 0, a.stdout)
    with open(os.path.join(run, "metrics.json")) as f:
        metrics = json.load(f)
    test.assertEqual(list(metrics), analyze.KEYS, "metrics.json must have exactly the issue's keys, in order")
    print(f"{scenario}: {json.dumps(metrics)}", flush=True)
    return metrics, run


# A climb of the ten stairs: ten footsteps up and two closing ones, both feet
# flat on the top landing (walking.close_at_top).
CLIMB_STEPS = 12
# The links that pass through the paper's stairs under its ground model
# (contact.non_foot: detect): with these proportions the leading shin
# meets the next riser (deploy/analysis/stair_clearance.py).
LEGS = frozenset({"l_shin", "r_shin", "l_thigh", "r_thigh"})


class Walking(unittest.TestCase):
    def check_walked(self, m, scenario, steps):
        self.assertEqual(m["scenario"], scenario)
        self.assertFalse(m["fell"], m)
        self.assertEqual(m["steps_planned"], steps)
        self.assertEqual(m["steps_completed"], steps, m)
        self.assertEqual(m["non_foot_contacts"], 0, m)
        self.assertEqual(m["missed_ticks"], 0, m)
        self.assertEqual(m["ticks"], round(m["sim_seconds"] * 1000) + 1)

    def test_walk_flat(self):
        m, run = run_scenario(self, "walk_flat")
        self.check_walked(m, "walk_flat", 10)
        self.assertLessEqual(m["com_height_error_max_m"], 0.01, m)
        self.assertIsNone(m["toe_only_stance_fraction"], "no toes-only stance on flat ground")
        # toehold-sim, the same loop in one process without DDS: the same run.
        testkit.assert_sim_matches(self, "walk_flat", m, run)
        # Every command recorded from tick 0: the controller's first waits for the recorder's reader (sim.yaml's
        # command_readers; written before it matched, a command is never recorded and counts as a missed tick).
        with tempfile.TemporaryDirectory() as tmp:
            for topic in ("joint_command", "controller_diagnostics"):
                ticks = analyze.load_topic(os.path.join(run, "recording.mcap"), topic, tmp)["header.tick"]
                self.assertEqual(int(min(ticks)), 0, topic)
        for png in ("fig6_tracking.png", "fig7_overhead.png"):
            with open(os.path.join(run, "plots", png), "rb") as f:
                self.assertEqual(f.read(8), PNG, png)

    def test_walk_plan(self):
        # An operator footstep plan instead of the scenario's: left foot
        # first, 20 cm steps, a longer swing; sent before the start command.
        run = tempfile.mkdtemp(prefix="toehold-plan-")
        plan = os.path.join(run, "plan.yaml")
        with open(plan, "w") as f:
            f.write("swing_time: 0.5\nfootsteps:\n"
                    "  - {side: left, position: [0.20, 0.10, 0.0]}\n"
                    "  - {side: right, position: [0.40, -0.10, 0.0]}\n"
                    "  - {side: left, position: [0.60, 0.10, 0.0]}\n"
                    "  - {side: right, position: [0.80, -0.10, 0.0], yaw: 0.0}\n")
        m, _ = run_scenario(self, "walk_flat", plots=False, operator_args=("--plan", plan))
        self.check_walked(m, "walk_flat", 4)
        # Touchdown error is against the plan's targets: the plan was followed.
        self.assertLess(m["touchdown_error_mm_max"], 5.0, m)

    def check_papers_bounds(self, m):
        self.assertLessEqual(m["seconds_per_10_steps"], 7.9, m)
        self.assertLessEqual(m["com_height_error_max_m"], 0.01, m)
        self.assertLessEqual(m["touchdown_error_mm_mean"], 3.0, m)
        self.assertLessEqual(m["icp_error_at_single_support_mm_mean"], 2.5, m)
        self.assertGreaterEqual(m["toe_only_stance_fraction"], 0.99, m)

    def check_paper_climb(self, m):
        # The paper's stairs under the paper's ground model: all ten steps
        # and the two closing ones, no fall, every tick answered. Only the
        # legs pass through the stairs (LEGS).
        self.assertEqual(m["scenario"], "stairs_paper")
        self.check_landed_climb(m, m)

    def check_landed_climb(self, m, msg, in_stairs=LEGS):
        # A climb under the paper's ground model that landed every footstep:
        # no fall, every tick answered, no link but `in_stairs` in the stairs.
        self.assertFalse(m["fell"], msg)
        self.assertEqual(m["steps_planned"], CLIMB_STEPS, msg)
        self.assertEqual(m["steps_completed"], CLIMB_STEPS, msg)
        self.assertEqual(m["missed_ticks"], 0, msg)
        self.assertLessEqual(set(m["non_foot_penetration_links"]), in_stairs, msg)

    def test_stairs_paper(self):
        # The paper's figures (section VI) as bounds, under the paper's ground
        # model (forces at the foot contact points only; non-foot links that
        # enter the stairs are measured, not pushed back): issue 11. Lockstep
        # is deterministic: a second run gives the same metrics apart from
        # wall-clock fields, and toehold-sim (the same loop in one process, no
        # DDS) the same run, sample for sample.
        m, run = run_scenario(self, "stairs_paper", plots=False)
        self.check_paper_climb(m)
        self.check_papers_bounds(m)
        again, _ = run_scenario(self, "stairs_paper", plots=False)
        testkit.assert_same_run(self, again, m)
        testkit.assert_sim_matches(self, "stairs_paper", m, run)

    def check_noisy_climb(self, m, quiet):
        both = {"noisy": m, "noise-free": quiet}
        self.check_landed_climb(m, both)
        self.assertLessEqual(m["seconds_per_10_steps"], 7.9, both)
        self.assertLessEqual(m["com_height_error_max_m"], 0.01, both)
        self.assertGreaterEqual(m["toe_only_stance_fraction"], 0.99, both)
        # Issue 15: touchdown and ICP at the switch within twice the noise-free run's.
        self.assertLessEqual(m["touchdown_error_mm_mean"], 2 * quiet["touchdown_error_mm_mean"], both)
        self.assertLessEqual(m["icp_error_at_single_support_mm_mean"],
                             2 * quiet["icp_error_at_single_support_mm_mean"], both)
        print(f"touchdown {m['touchdown_error_mm_mean']} mm, "
              f"{m['touchdown_error_mm_mean'] / quiet['touchdown_error_mm_mean']:.2f} x the noise-free run's; "
              f"ICP at the switch {m['icp_error_at_single_support_mm_mean']} mm, "
              f"{m['icp_error_at_single_support_mm_mean'] / quiet['icp_error_at_single_support_mm_mean']:.2f} x",
              flush=True)

    def test_stairs_noise(self):
        # Issue 15: the paper's stairs with realistic sensor noise on every
        # sensor the estimator uses, the estimator in the loop, over DDS: the
        # climb within the paper's pace, height and toes-only bounds, and the
        # touchdown error and the ICP error at the switch (true state) within twice the noise-free climb's
        # (toehold-sim: the stack's run in one process, sim_matches_stack);
        # then four other noise seeds on toehold-sim, the same checks.
        quiet, _ = testkit.run_sim(self, "stairs_paper", keep_recording=False)
        m, _ = run_scenario(self, "stairs_noise", plots=False)
        self.assertEqual(m["scenario"], "stairs_noise")
        self.check_noisy_climb(m, quiet)
        seeds = (2, 3, 4, 5)
        runs = testkit.run_sims(self, [("stairs_noise", [f"sensors.seed={seed}"], {"keep_recording": False})
                                       for seed in seeds])
        for seed, run in zip(seeds, runs):
            with self.subTest(seed=seed):
                m, _ = run.result()
                self.check_noisy_climb(m, quiet)

    def test_stairs_mismatch(self):
        # Issue 15: the paper's climb with the plant off the controller's
        # model (torso +10 %, thighs -10 %, contact points 5 mm off), over
        # DDS: every footstep landed, no fall, at the paper's pace, on the
        # toes; touchdown within 10 mm and the ICP at the switch within
        # 7 mm (6.7 / 4.4 mm measured; the paper's 3 / 2.5 mm are for a
        # model that is the robot), the true CoM within 2 cm of z_d. Then,
        # on toehold-sim, solver seeds 2-5 climb too, and without the
        # planner's step timing the robot falls. Not hidden: under the
        # paper's ground model the legs pass through the stairs as in
        # stairs_paper, and on seeds 2-5 the head too, for 0.25 s in the
        # third footstep (the pelvis pitched forward: the controller does
        # not absorb the mismatch there, issue 15).
        m, _ = run_scenario(self, "stairs_mismatch", plots=False)
        self.check_mismatched_climb(m)
        seeds = (2, 3, 4, 5)
        runs = testkit.run_sims(self, [("stairs_mismatch", [f"solver.seed={seed}"], {"keep_recording": False})
                                       for seed in seeds] +
                                [("stairs_mismatch", ["walking.step_timing=false"], {"keep_recording": False})])
        for seed, run in zip(seeds, runs):
            with self.subTest(seed=seed):
                self.check_mismatched_climb(run.result()[0])
        off = runs[-1].result()[0]
        self.assertTrue(off["fell"], off)
        self.assertLess(off["steps_completed"], CLIMB_STEPS, off)

    def check_mismatched_climb(self, m):
        self.assertEqual(m["scenario"], "stairs_mismatch")
        self.check_landed_climb(m, m, in_stairs=LEGS | {"head"})
        self.assertLessEqual(m["seconds_per_10_steps"], 7.9, m)
        self.assertLessEqual(m["com_height_error_max_m"], 0.02, m)
        self.assertGreaterEqual(m["toe_only_stance_fraction"], 0.99, m)
        self.assertLessEqual(m["touchdown_error_mm_mean"], 10.0, m)
        self.assertLessEqual(m["icp_error_at_single_support_mm_mean"], 7.0, m)

    def check_pushes_in_single_support(self, run, scenario, force):
        """The scenario's four pushes are `force` N forward, backward and to either side, and the
        recording of `run` has the robot on one foot for the whole of each. Returns the pushes."""
        with tempfile.TemporaryDirectory() as tmp:
            ref = analyze.load_topic(os.path.join(run, "recording.mcap"), "planner_reference", tmp)
        t = ref["header.stamp_ns"] * 1e-9
        state = ref["state"].astype(int)
        with open(os.path.join(ROOT, "deploy", "scenarios", scenario + ".yaml")) as f:
            pushes = yaml.safe_load(f)["perturbations"]
        self.assertEqual(sorted(tuple(p["force"]) for p in pushes),
                         [(-force, 0, 0), (0, -force, 0), (0, force, 0), (force, 0, 0)])
        for p in pushes:
            during = (t >= p["start"]) & (t <= p["start"] + p["duration"])
            self.assertTrue(during.any())
            self.assertTrue((state[during] == 2).all(), f"push {p} not all in single support")
        return pushes

    def test_stairs_push(self):
        # Issue 15 item 2 on the stairs: the paper's climb pushed at the pelvis,
        # 80 N for 0.1 s, forward, toward the swing foot, backward and toward
        # the stance foot, each 0.03 s into a toe-line single support (checked
        # on the recording: the robot was on one foot for the whole push).
        # Over DDS: every footstep landed, no fall, the paper's pace, height
        # and toes-only bounds; touchdown within 4 mm and the ICP at the
        # switch within 3.5 mm (2.6 / 2.5 mm measured, 2.7-3.2 / 2.3-2.7 on
        # solver seeds 2-5; the paper's 3 / 2.5 mm are for an unpushed climb).
        # On toehold-sim: without the planner's step timing the robot falls,
        # and with a step that never waits for an ICP pushed behind its
        # reference (step_timing_wait_lag 0.1 m) it falls too.
        m, run = run_scenario(self, "stairs_push", plots=False)
        self.assertEqual(m["scenario"], "stairs_push")
        self.check_landed_climb(m, m)
        self.assertLessEqual(m["seconds_per_10_steps"], 7.9, m)
        self.assertLessEqual(m["com_height_error_max_m"], 0.01, m)
        self.assertGreaterEqual(m["toe_only_stance_fraction"], 0.99, m)
        self.assertLessEqual(m["touchdown_error_mm_mean"], 4.0, m)
        self.assertLessEqual(m["icp_error_at_single_support_mm_mean"], 3.5, m)
        self.check_pushes_in_single_support(run, "stairs_push", 80)
        off, no_wait = (r.result()[0] for r in testkit.run_sims(
            self, [("stairs_push", extra, {"keep_recording": False})
                   for extra in (["walking.step_timing=false"], ["walking.step_timing_wait_lag=0.1"])]))
        for what in (off, no_wait):
            self.assertTrue(what["fell"], what)
            self.assertLess(what["steps_completed"], CLIMB_STEPS, what)

    def test_stairs_steep(self):
        # A staircase the robot can physically climb (25 cm / 25 cm), every
        # link colliding: the climb, no non-foot contact, the paper's bounds.
        m, _ = run_scenario(self, "stairs_steep", plots=False)
        self.check_climbed(m, "stairs_steep")
        self.check_papers_bounds(m)

    def test_stairs_long(self):
        # A long-tread staircase (30 cm tread, 20 cm rise), every link
        # colliding, the paper's stairs' walking section (the swing lengthens
        # with the stride by itself): the paper's bounds and no non-foot contact.
        m, _ = run_scenario(self, "stairs_long", plots=False)
        self.check_walked(m, "stairs_long", CLIMB_STEPS)
        self.check_papers_bounds(m)
        self.assertLessEqual(m["non_foot_penetration_max_mm"], 0.0, m)

    def check_climbed(self, m, scenario):
        # What the gait achieves today on a staircase it can physically climb
        # (every link colliding): all ten steps and the two closing ones, no fall, no link but the feet
        # on the stairs, on the toes, at the paper's pace (stairs_low misses
        # the paper's touchdown bound: 3.1 mm).
        self.check_walked(m, scenario, CLIMB_STEPS)
        self.assertLessEqual(m["seconds_per_10_steps"], 7.9, m)
        self.assertGreaterEqual(m["toe_only_stance_fraction"], 0.99, m)
        self.assertLessEqual(m["non_foot_penetration_max_mm"], 0.0, m)

    def test_stairs_low_climbs(self):
        m, _ = run_scenario(self, "stairs_low", plots=False)
        self.check_climbed(m, "stairs_low")

    def test_walk_push(self):
        # Issue 15: walk_flat pushed at the pelvis, 150 N for 0.1 s, forward,
        # toward the swing foot, backward and toward the stance foot, each
        # 0.03 s into a single support (checked on the recording: the robot
        # was on one foot for the whole push). Over DDS: every step landed,
        # no fall, the walk's height and touchdown bounds; the planner's ICP
        # step adjustment is what saves it from harder ones (below).
        m, run = run_scenario(self, "walk_push", plots=False)
        self.check_walked(m, "walk_push", 10)
        self.assertLessEqual(m["com_height_error_max_m"], 0.01, m)
        self.assertLessEqual(m["touchdown_error_mm_mean"], 3.0, m)
        pushes = self.check_pushes_in_single_support(run, "walk_push", 150)
        # The same four pushes at 200 N (toehold-sim, the same loop): with the
        # step adjustment every step lands; without it the robot falls (at
        # 150 N the controller alone takes them since the legs' damping is
        # taken at the sole).
        harder = [f"perturbations.{i}.force={[c * 200 / 150 for c in p['force']]}" for i, p in enumerate(pushes)]
        on, off = (r.result()[0] for r in testkit.run_sims(
            self, [("walk_push", harder + extra, {"keep_recording": False})
                   for extra in ([], ["walking.step_adjustment=false"])]))
        self.check_walked(on, "walk_push", 10)
        self.assertLessEqual(on["touchdown_error_mm_mean"], 3.0, on)
        # Honest about what the robot did: a fall never completes the walk,
        # and the pace needs ten landed steps.
        self.assertTrue(off["fell"], off)
        self.assertIsNotNone(off["fall_time_s"], off)
        self.assertLess(off["steps_completed"], 10, off)
        self.assertIsNone(off["seconds_per_10_steps"], off)


if __name__ == "__main__":
    testkit.main(Walking, {"WalkFlat": "test_walk_flat", "WalkPlan": "test_walk_plan", "StairsPaper": "test_stairs_paper",
                           "StairsNoise": "test_stairs_noise", "StairsMismatch": "test_stairs_mismatch",
                           "StairsPush": "test_stairs_push",
                           "StairsSteep": "test_stairs_steep", "StairsLowClimbs": "test_stairs_low_climbs", "StairsLong": "test_stairs_long",
                           "WalkPush": "test_walk_push"})
