#!/usr/bin/python3
"""The gait off its tuned point, on toehold-sim (the DDS stack's run, in one
process: sim_matches_stack): the scenario's walking section unchanged but
for the varied key, metrics from the recording (deploy/analyze).

    test_gait_envelope.py Flat | FlatLimits | Stairs | PaperGround | Elsewhere | FarFromTheOrigin

Flat: step lengths 0.15-0.35 m and swing times 0.35-0.6 s (the corners and
the middle) walk ten steps with walk_flat's bounds, every touchdown within
the paper's 3 mm. The swing time given is a
lower bound: the planner stretches a swing to stride / swing_speed_max
(1.12 m/s, Planner.LongStridesSwingLongerAtTheSwingFootsSpeedLimit), so
the 0.35 s corner swings 0.446 s at 0.25 m, 0.536 s at 0.30 m and 0.625 s
at 0.35 m, where it is the same run as the 0.6 s corner. FlatLimits: without
the controller's joint-limit bounds and walking.toe_off_at_reach (both on by
default) the 0.30 m / 0.35 s corner drives the trailing hip into its stop
and 0.35 m steps land 7.3 mm off (14 mm with the damping of before); with them no joint meets a limit at any
corner. Stairs: the staircases of
the rise x tread map that climb today (README, deploy/sweep), every link
colliding: ten steps, no fall, no non-foot contact, on the toes (30/30, on
its shin's 0-3 mm edge, left the list when the legs' damping moved to the
sole, falling with solver seeds 1 and 4; it came back when the tilt and yaw
loops took the robot's own composite inertia, and climbs with seeds 1-5).
PaperGround: four staircases of the map under the paper's ground model
(30/35 among them, which fell at its third footstep until the same change)
and the paper's stairs with a 0.35 s swing. FarFromTheOrigin: stairs_steep
9 m from the world origin and at it, on toehold-sim: with --gain
cop_on_edge=1e-9 every metric the same, with the default (exact comparisons
in the CoP distribution) not.
"""
import os
import sys
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))),
                                "deploy", "analysis"))
import analyze as A  # noqa: E402
import testkit  # noqa: E402


class GaitEnvelope(unittest.TestCase):
    def start(self, scenario, cases, args=()):
        """The cases' toehold-sim runs, started (testkit.run_sims): pass them to check_runs."""
        return testkit.run_sims(self, [(scenario, [f"{k}={v}" for k, v in case.items()],
                                        {"keep_recording": False, "args": args}) for case in cases])

    def check_runs(self, scenario, cases, check, steps, collide=True, args=(), runs=None):
        """Each case a {key: value} of --set overrides; `check(metrics, case, what)` adds its bounds;
        `steps` the footsteps planned (a climb of ten stairs: ten and the two closing ones on the top);
        `collide`: every link collides (no non-foot contact allowed), else the paper's ground model;
        `args` more toehold-sim options for every case; `runs` the cases' runs if started already (start)."""
        if runs is None:
            runs = self.start(scenario, cases, args)
        for case, run in zip(cases, runs):
            with self.subTest(**case):
                m, _ = run.result()
                what = f"{case}: {m}"
                self.assertFalse(m["fell"], what)
                self.assertEqual(m["steps_completed"], m["steps_planned"], what)
                self.assertEqual(m["steps_planned"], steps, what)
                if collide:
                    self.assertEqual(m["non_foot_contacts"], 0, what)
                self.assertEqual(m["missed_ticks"], 0, what)
                self.assertLessEqual(m["com_height_error_max_m"], 0.01, what)
                check(m, case, what)

    def test_flat(self):
        def check(m, case, what):
            self.assertLessEqual(m["touchdown_error_mm_mean"], 3.0, what)
            self.assertEqual(m["joint_limit_impacts"], 0, what)  # test_flat_limits: without the bounds, not so
        self.check_runs("walk_flat", [{"walking.step_length": length, "walking.swing_time": swing}
                                      for length in (0.15, 0.25, 0.30, 0.35) for swing in (0.35, 0.60)], check, 10)

    def test_flat_limits(self):
        # Issue 15 item 4, joint-limit avoidance: at 0.30 m steps with a
        # 0.35 s swing and neither the controller's limit bounds nor the
        # trailing heel rising when its leg runs out of reach, the trailing
        # hip reaches its extension stop (2.9 rad/s just after lift-off;
        # 10.6 rad/s with the fixed tilt/yaw inertias of before 2026-12-24),
        # and 0.35 m steps land 7.3 mm off, past walk_flat's 3 mm, their
        # hips and spine at their stops 12 times, up to 12.7 rad/s. With both
        # (the defaults) no joint reaches a limit at more than 1 rad/s
        # (analyze.py's LIMIT_IMPACT_SPEED) at any corner of the flat envelope
        # and every one lands within 3 mm (test_flat, the same corners).
        off = {"walking.toe_off_at_reach": "false"}
        cases = [dict(off, **{"walking.step_length": length, "walking.swing_time": 0.35}) for length in (0.30, 0.35)]
        hip, long = (r.result()[0] for r in self.start("walk_flat", cases, ("--gain", "limit_deceleration=0")))
        self.assertGreaterEqual(hip["joint_limit_impacts"], 1, hip)
        self.assertIn("l_hip_pitch", hip["joint_limit_impact_joints"], hip)
        self.assertGreater(long["touchdown_error_mm_mean"], 3.0, long)
        self.assertGreaterEqual(long["joint_limit_impacts"], 1, long)
        self.assertTrue({"l_hip_pitch", "r_hip_pitch"} & set(long["joint_limit_impact_joints"]), long)
        self.assertGreater(long["joint_limit_impact_speed_max"], 3.0, long)

    def test_stairs(self):
        def check(m, case, what):
            self.assertGreaterEqual(m["toe_only_stance_fraction"], 0.99, what)
            self.assertLessEqual(m["non_foot_penetration_max_mm"], 0.0, what)
        self.check_runs("stairs_steep", [{"world.stairs.tread": tread, "world.stairs.rise": rise}
                                         for tread, rise in ((0.15, 0.15), (0.20, 0.15), (0.20, 0.20), (0.20, 0.25),
                                                             (0.25, 0.15), (0.30, 0.15), (0.30, 0.25), (0.30, 0.30))],
                        check, 12)

    def test_paper_ground(self):
        def check(m, case, what):
            self.assertGreaterEqual(m["toe_only_stance_fraction"], 0.99, what)
            self.assertLessEqual(m["seconds_per_10_steps"], 7.9, what)
            self.assertLessEqual(set(m["non_foot_penetration_links"]), {"l_shin", "r_shin", "l_thigh", "r_thigh"}, what)
        # and the paper's stairs asked for a 0.35 s swing: two 35 cm rises a
        # swing stretch it to 0.449 s (walking.swing_lift_speed_max; at
        # 0.35 s the climb fell at its seventh step).
        self.check_runs("stairs_paper", [{"world.stairs.tread": tread, "world.stairs.rise": rise}
                                         for tread, rise in ((0.15, 0.30), (0.20, 0.35), (0.25, 0.30), (0.30, 0.35))]
                        + [{"walking.swing_time": 0.35}], check, 12, collide=False)

    def test_elsewhere(self):
        # The same walk and climb away from the world origin (the robot, and
        # the stairs, moved; the estimator's world frame set at the start by
        # the scenario), and a walk 9 m long: with the legs' damped least
        # squares at the sole (Gains::dls_at_sole, the default) the gait is
        # the same wherever the robot is. With that damping at the world origin
        # (--gain dls_at_sole=false) the moved walk and climb fall at their
        # first steps and the long walk's last steps land 9-25 mm off (README,
        # "The legs' damped least squares, measured at the origin").
        def check(m, case, what):
            self.assertLessEqual(m["touchdown_error_mm_mean"], 3.0, what)

        def check_long(m, case, what):
            check(m, case, what)
            self.assertLessEqual(m["touchdown_error_mm_max"], 3.0, what)  # the last steps too
        flat = [{"robot.pelvis_position": "[20.0, 10.0, auto]"}]
        long = [{"walking.steps": 30, "walking.step_length": 0.30}]  # duration: auto, the walk's nominal end + 2 s
        steep = [{"robot.pelvis_position": "[9.0, 0.0, auto]", "world.stairs.start_x": 9.2}]
        flat_runs, long_runs, steep_runs = self.start("walk_flat", flat), self.start("walk_flat", long), \
            self.start("stairs_steep", steep)
        self.check_runs("walk_flat", flat, check, 10, runs=flat_runs)
        self.check_runs("walk_flat", long, check_long, 30, runs=long_runs)
        self.check_runs("stairs_steep", steep, check, 12, runs=steep_runs)

    def test_far_from_the_origin(self):
        # The climb 9 m from the world origin against the climb at it, on
        # toehold-sim: with the controller's CoP distribution taking a desired
        # CoP on a bridge between the feet as on it (--gain cop_on_edge=1e-9)
        # every metric is the same (the plant, estimator, planner and
        # controller are translation invariant). With exact comparisons (the
        # default) the split of such a CoP follows the rounding of the
        # position: the first tick's command differs by 30 N m and the climbs
        # differ (Gains::cop_on_edge).
        moved = ["robot.pelvis_position=[9.0, 0.0, auto]", "world.stairs.start_x=9.2"]
        on = ["--gain", "cop_on_edge=1e-9"]
        runs = testkit.run_sims(self, [("stairs_steep", [], {"args": on, "keep_recording": False}),
                                       ("stairs_steep", moved, {"args": on, "keep_recording": False}),
                                       ("stairs_steep", [], {"keep_recording": False}),
                                       ("stairs_steep", moved, {"keep_recording": False})])
        here, there, exact_here, exact_there = (r.result()[0] for r in runs)
        ignore = set(A.WALL_CLOCK_KEYS) | set(A.RECORDING_KEYS) | {"scenario"}
        self.assertFalse(here["fell"], here)
        self.assertEqual(here["steps_completed"], 12, here)
        self.assertEqual({k: v for k, v in here.items() if k not in ignore},
                         {k: v for k, v in there.items() if k not in ignore})
        self.assertNotEqual(exact_here["touchdown_error_mm_mean"], exact_there["touchdown_error_mm_mean"])


if __name__ == "__main__":
    testkit.main(GaitEnvelope, {"Flat": "test_flat", "FlatLimits": "test_flat_limits", "Stairs": "test_stairs",
                                "PaperGround": "test_paper_ground", "Elsewhere": "test_elsewhere",
                                "FarFromTheOrigin": "test_far_from_the_origin"})
