#!/usr/bin/python3
"""Services killed mid-run (SIGKILL) and started again by deploy/launch
(`restart`), the stack launched from deploy/stacks/sim.yaml:

Controller (restart: 3 in sim.yaml): the lockstep chain resumes where it
stopped and the robot stands the scenario to its end, every tick stepped
with its own command (the plant waits meanwhile: a simulation's time stands
still), the recording whole. The new controller's commands are refused as a
second writer's until the dead one's DDS lease runs out.

Plant (restart: 1 added to a copy of sim.yaml): the new plant starts the
scenario again at tick 0; once the dead plant's lease runs out the estimator
takes the new source, starts again as at start-up (a new world frame) on a
new writer, and the planner and the controller follow in turn, so the new
run goes to its last tick with the estimate on the true CoM.

Planner (restart: 3 in sim.yaml), killed standing after walk_flat's ten
steps: started again it refuses the operator's START it gets as the topic's
history (written before it started: its predecessor's) and holds the robot
where it stands, to the scenario's end.

Planner on the stairs, killed 0.05 s into stairs_paper's fifth swing:
started again it takes the robot over as it is, finishes the step onto its
stair and halts there, standing to the scenario's end.

Estimator (restart: 3 in sim.yaml), killed standing on stairs_paper's top
landing: started again it takes the world frame from the planner's last
reference (the planner's writer keeps it: transient-local), the planner and
the controller follow the new source, and the estimate is on the true CoM
to the scenario's end.

Bridge (restart: 1 in bridge_mock.yaml, realtime, the wall clock), killed
once it applies torque: started again it holds joint damping, latched, until
the operator's resume, and then re-arms.

Either way the launch exits 1 (a service crashed) and says which.

    test_restart.py Estimator | Planner | PlannerOnStairs | Controller | Plant | Bridge
"""
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import testkit  # noqa: E402

ROOT, BIN = testkit.ROOT, testkit.BIN


def analysis():
    """deploy/analysis/analyze.py, reading recordings with this build's toehold-bag."""
    sys.path.insert(0, os.path.join(ROOT, "deploy", "analysis"))
    import analyze
    os.environ["TOEHOLD_BAG"] = os.path.join(BIN, "toehold-bag")
    return analyze


class Restart(unittest.TestCase):
    @staticmethod
    def launch(stack, run, *sets):
        """deploy/launch `stack` recording into `run`, with these --set values; the Popen, output piped."""
        args = [os.path.join(ROOT, "deploy", "launch"), stack, "--bin-dir", BIN, "--log", os.path.join(run, "launch.log"),
                "--set", f"recording={os.path.join(run, 'recording.mcap')}"]
        for v in sets:
            args += ["--set", v]
        return subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)

    def run_and_kill(self, service, stack=None, scenario="stand", at=1.5, duration=-1):
        """Launches `scenario` (`duration` s, -1: the scenario's), SIGKILLs `service` `at` s (simulated) into it;
        (launch output, run dir)."""
        run = tempfile.mkdtemp(prefix="toehold-restart-")
        self.addCleanup(shutil.rmtree, run, True)
        p = self.launch(stack or os.path.join(ROOT, "deploy", "stacks", "sim.yaml"), run, f"scenario={scenario}",
                        "mode=", f"duration={duration:g}")
        out, pid, killed = [], None, None
        deadline = time.monotonic() + 240
        for line in p.stdout:
            out.append(line)
            m = re.search(rf"\[launch\] started {service} \(pid (\d+)\)", line)
            if m and killed is None:
                pid = int(m.group(1))
            # Once the chain has run `at` s (the planner's progress line), kill it.
            t = re.search(r"\[planner\].*progress t = ([0-9.]+) s", line)
            if killed is None and t and float(t.group(1)) >= at:
                os.kill(pid, signal.SIGKILL)
                killed = pid
            self.assertLess(time.monotonic(), deadline, "".join(out[-40:]))
        p.wait(timeout=30)
        text = "".join(out)
        self.assertIsNotNone(killed, text[-4000:])
        self.assertEqual(p.returncode, 1, text[-4000:])
        return text, run

    def test_a_killed_plant_is_started_again_and_the_chain_follows_it(self):
        with open(os.path.join(ROOT, "deploy", "stacks", "sim.yaml")) as f:
            text = f.read()
        old = "    ends_launch: true\n  - name: estimator"
        self.assertIn(old, text)
        stack = tempfile.NamedTemporaryFile("w", suffix=".yaml", delete=False)
        self.addCleanup(os.unlink, stack.name)
        stack.write(text.replace(old, "    ends_launch: true\n    restart: 1\n  - name: estimator"))
        stack.close()
        text, run = self.run_and_kill("plant", stack.name)
        self.assertIn("ERROR: service 'plant' exited unexpectedly (killed by SIGKILL); restarting it (1 of 1)", text)
        for service, topic in (("estimator", "robot_state"), ("planner", "estimator_state"),
                               ("controller", "estimator_state")):
            self.assertRegex(text, rf"\[{service}\] .*{topic}: a new source \(the one before it is gone", service)
        self.assertIn("stopped at tick 5000 (t = 5.000 s)", text)
        # The new run's last tick (the first plant was killed at 1.5 s): the estimate on the true CoM, the
        # robot standing.
        recording = os.path.join(run, "recording.mcap")
        with tempfile.TemporaryDirectory() as tmp:
            A = analysis()
            gt, est = A.load_topic(recording, "ground_truth", tmp), A.load_topic(recording, "estimator_state", tmp)
        g = [i for i in range(len(gt["header.tick"])) if gt["header.tick"][i] == 5000]
        e = [i for i in range(len(est["header.tick"])) if est["header.tick"][i] == 5000]
        self.assertTrue(g and e, "no tick 5000 recorded")
        for axis in "xyz":
            self.assertLess(abs(gt[f"com.{axis}"][g[-1]] - est[f"com.{axis}"][e[-1]]), 0.01, axis)
        self.assertGreater(gt["com.z"][g[-1]], 0.9)
        self.assertEqual(est["valid"][e[-1]], 1)
        # deploy/analyze tells the two runs apart and measures the last, whole one (ticks 0-5000): by
        # tick alone the first run's ticks 0-1500 would stand in for the second's.
        m = testkit.analyze_run(self, run, "stand")
        print(json.dumps(m), flush=True)
        self.assertEqual(m["runs_in_recording"], 2, m)
        self.assertEqual(m["ticks"], 5001, m)
        self.assertFalse(m["fell"], m)

    def test_a_killed_planner_is_started_again_and_does_not_replay_the_start(self):
        # walk_flat's ten steps are done by 9 s; the planner dies at 10 s, standing. Started again it loads
        # the scenario's footsteps, and the operator's START reaches it as the topic's history: replayed, it
        # would walk them again from the world origin's first step, 2.5 m behind the robot.
        text, run = self.run_and_kill("planner", scenario="walk_flat", at=10.0, duration=12)
        self.assertIn("ERROR: service 'planner' exited unexpectedly (killed by SIGKILL); restarting it (1 of 3)", text)
        self.assertIn("started again (TOEHOLD_RESTART=1): operator commands written before now are not replayed", text)
        self.assertRegex(text, r"\[planner\].*operator command: start \(seq \d+\) written [0-9.]+ s before this "
                               r"planner started again: its predecessor's, not replayed")
        after = text[text.index("restarting it (1 of 3)"):]
        self.assertNotRegex(after, r"\[planner\].*t = [0-9.]+ s: .*start", "the START was replayed")
        self.assertIn("stopped at tick 12000 (t = 12.000 s)", text)
        recording = os.path.join(run, "recording.mcap")
        A = analysis()
        with tempfile.TemporaryDirectory() as tmp:
            gt = A.by_tick(A.load_topic(recording, "ground_truth", tmp))
        t, x, z = gt["header.stamp_ns"] * 1e-9, gt["com.x"], gt["com.z"]
        at_kill = (float(x[t >= 10.0][0]), float(z[t >= 10.0][0]))
        # Standing at the end where it stood at the kill: the true CoM within 1 cm.
        self.assertLess(abs(float(x[-1]) - at_kill[0]), 0.01, (at_kill, float(x[-1])))
        self.assertLess(abs(float(z[-1]) - at_kill[1]), 0.01, (at_kill, float(z[-1])))
        self.assertGreater(at_kill[0], 2.0, "the walk was done before the kill")

    def test_a_planner_killed_in_a_stairs_single_support_is_started_again_and_finishes_the_step(self):
        # stairs_paper's fifth footstep is 0.05 s into its swing at 5 s. Started again, the planner takes the
        # robot over as it is (Planner::TakeOverMidWalk): the swing foot goes on to its stair, with what is left
        # of the swing, from the ICP and height the robot has, and the walk ends there in halt, the robot
        # standing on two stairs to the scenario's end. Started as at a first start, it halted at once on both
        # feet, one in the air, asking the CoM 31 cm up: the robot fell 0.5 s later.
        text, run = self.run_and_kill("planner", scenario="stairs_paper", at=5.0, duration=12)
        self.assertIn("ERROR: service 'planner' exited unexpectedly (killed by SIGKILL); restarting it (1 of 3)", text)
        after = text[text.index("restarting it (1 of 3)"):]
        self.assertRegex(after, r"\[planner\].*progress t = 5\.\d+ s: single support, 0/\d+ steps")
        self.assertRegex(after, r"\[planner\].*progress t = [0-9.]+ s: halt, 1/\d+ steps")
        self.assertNotIn("fall detected", after)
        self.assertIn("stopped at tick 12000 (t = 12.000 s)", text)
        m = testkit.analyze_run(self, run, "stairs_paper")
        print(json.dumps(m), flush=True)
        self.assertFalse(m["fell"], m)
        self.assertEqual(m["steps_completed"], 5, m)  # four before the kill, the fifth finished after it
        self.assertLessEqual(m["com_height_error_max_m"], 0.01, m)

    def test_a_killed_estimator_is_started_again_in_the_planners_world(self):
        # stairs_paper's climb is done by 10 s: the estimator dies at 11 s, the robot standing on the top
        # landing 3.5 m up. Started again it takes the world frame from the planner's last reference (the
        # scenario's start would put the ground under the feet at z = 0, the robot 1.6 m back); the planner
        # and the controller follow the new source, and the estimate stays on the true CoM.
        text, run = self.run_and_kill("estimator", scenario="stairs_paper", at=11.0, duration=12)
        self.assertIn("ERROR: service 'estimator' exited unexpectedly (killed by SIGKILL); restarting it (1 of 3)",
                      text)
        self.assertRegex(text, r"\[estimator\].*started again: the world frame from the planner's reference of tick "
                               r"\d+ \(soles at")
        for service in ("planner", "controller"):
            self.assertRegex(text, rf"\[{service}\] .*estimator_state: a new source \(the one before it is gone")
        self.assertIn("stopped at tick 12000 (t = 12.000 s)", text)
        recording = os.path.join(run, "recording.mcap")
        A = analysis()
        with tempfile.TemporaryDirectory() as tmp:
            gt = A.by_tick(A.load_topic(recording, "ground_truth", tmp))
            est = A.by_tick(A.load_topic(recording, "estimator_state", tmp))
        g = {int(k): i for i, k in enumerate(gt["header.tick"])}
        last = [i for i, k in enumerate(est["header.tick"]) if int(k) == 12000 and est["valid"][i] == 1]
        self.assertTrue(last, "no valid estimate of tick 12000")
        e, t = last[-1], g[12000]
        for axis in "xyz":
            self.assertLess(abs(gt[f"com.{axis}"][t] - est[f"com.{axis}"][e]), 0.01, axis)
        self.assertGreater(gt["com.z"][t], 4.0, "standing on the top landing")
        m = testkit.analyze_run(self, run, "stairs_paper")
        print(json.dumps(m), flush=True)
        self.assertFalse(m["fell"], m)
        self.assertEqual(m["steps_completed"], m["steps_planned"], m)

    def test_a_killed_controller_is_started_again_and_the_chain_resumes(self):
        text, run = self.run_and_kill("controller")
        recording = os.path.join(run, "recording.mcap")
        self.assertIn("ERROR: service 'controller' exited unexpectedly (killed by SIGKILL); restarting it (1 of 3)",
                      text)
        self.assertIn("service 'controller' was restarted after it died (killed by SIGKILL): exit status 1", text)
        self.assertIn("service 'plant' finished", text)
        self.assertIn("stopped at tick 5000 (t = 5.000 s)", text)
        m = testkit.analyze_run(self, run, "stand")
        print(json.dumps(m), flush=True)
        self.assertFalse(m["fell"], m)
        self.assertEqual(m["missed_ticks"], 0, m)
        self.assertEqual(m["ticks"], 5001, m)
        # Standing at the end as at the kill: the true CoM within 1 cm of its height then.
        A = analysis()
        with tempfile.TemporaryDirectory() as tmp:
            gt = A.by_tick(A.load_topic(recording, "ground_truth", tmp))
        t, z = gt["header.stamp_ns"] * 1e-9, gt["com.z"]
        at_kill = float(z[t >= 1.5][0])
        self.assertLess(abs(float(z[-1]) - at_kill), 0.01, (at_kill, float(z[-1])))

    def test_a_killed_realtime_bridge_is_started_again_and_holds_damping_until_the_resume(self):
        # deploy/stacks/bridge_mock.yaml on the wall clock (restart: 1 on the bridge): the bridge dies once it
        # applies the controller's torque; started again it holds joint damping, latched, while the chain
        # follows its new robot_state (after the dead one's lease) and until `toehold-operator --realtime
        # --resume`, run with its defaults, as a user would; then it re-arms and takes torque again. Before the
        # operator waited for the robot seam's own reader, 6 of 20 such resumes were lost: written once the
        # recorder matched, the operator gone before the bridge's reader matched a millisecond later.
        run = tempfile.mkdtemp(prefix="toehold-restart-")
        self.addCleanup(shutil.rmtree, run, True)
        p = self.launch(os.path.join(ROOT, "deploy", "stacks", "bridge_mock.yaml"), run, "duration=16")
        self.addCleanup(lambda: p.poll() is not None or (p.kill(), p.wait()))
        out, pid, killed, resume = [], None, False, None
        deadline = time.monotonic() + 120
        for line in p.stdout:
            out.append(line)
            m = re.search(r"\[launch\] started bridge \(pid (\d+)\)", line)
            if m and pid is None:
                pid = int(m.group(1))
            if not killed and line.startswith("[bridge]") and "leaving safe mode" in line:
                os.kill(pid, signal.SIGKILL)
                killed = True
            if killed and resume is None and re.search(r"\[controller\].*planner_reference: a new source", line):
                resume = subprocess.run([os.path.join(BIN, "toehold-operator"), "--realtime", "--resume"],
                                        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=60)
            self.assertLess(time.monotonic(), deadline, "".join(out[-40:]))
        p.wait(timeout=30)
        text = "".join(out)
        self.assertTrue(killed, text[-4000:])
        self.assertIsNotNone(resume, "the chain never followed the new bridge: " + text[-4000:])
        self.assertEqual(resume.returncode, 0, resume.stdout)
        self.assertIn("ERROR: service 'bridge' exited unexpectedly (killed by SIGKILL); restarting it (1 of 1)", text)
        after = [line for line in text[text.index("restarting it (1 of 1)"):].splitlines() if line.startswith("[bridge]")]
        said = lambda what: next((i for i, line in enumerate(after) if what in line), None)  # noqa: E731
        latched, resumed, armed = (said("safe mode latched (started again after it died (deploy/launch restart 1))"),
                                   said("operator resume at tick"), said("leaving safe mode"))
        self.assertIsNotNone(latched, "\n".join(after))
        self.assertIsNotNone(resumed, "the resume never reached the bridge:\n" + "\n".join(after))
        self.assertIsNotNone(armed, "\n".join(after))
        self.assertLess(latched, resumed)
        self.assertLess(resumed, armed, "torque before the resume")
        self.assertRegex(after[armed], r"valid joint_command again at tick \d+: leaving safe mode")
        self.assertEqual(p.returncode, 1, text[-4000:])


if __name__ == "__main__":
    testkit.main(Restart, {"Estimator": "test_a_killed_estimator_is_started_again_in_the_planners_world",
                           "Planner": "test_a_killed_planner_is_started_again_and_does_not_replay_the_start",
                           "PlannerOnStairs":
                               "test_a_planner_killed_in_a_stairs_single_support_is_started_again_and_finishes_the_step",
                           "Controller": "test_a_killed_controller_is_started_again_and_the_chain_resumes",
                           "Plant": "test_a_killed_plant_is_started_again_and_the_chain_follows_it",
                           "Bridge": "test_a_killed_realtime_bridge_is_started_again_and_holds_damping_until_the_resume"})
