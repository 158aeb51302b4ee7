#!/usr/bin/python3
"""A controller killed mid-run (SIGKILL) and started again by deploy/launch
(deploy/stacks/sim.yaml: restart): the lockstep chain resumes where it
stopped and the robot stands the scenario to its end, every tick stepped
with its own command (the plant waits meanwhile: a simulation's time stands
still), the recording whole. The new controller's commands are refused as a
second writer's until the dead one's DDS lease runs out; the launch exits 1
(a service crashed) and says which.

    test_restart.py Controller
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


class Restart(unittest.TestCase):
    def test_a_killed_controller_is_started_again_and_the_chain_resumes(self):
        run = tempfile.mkdtemp(prefix="toehold-restart-")
        self.addCleanup(shutil.rmtree, run, True)
        recording = os.path.join(run, "recording.mcap")
        p = subprocess.Popen([os.path.join(ROOT, "deploy", "launch"), os.path.join(ROOT, "deploy", "stacks", "sim.yaml"),
                              "--bin-dir", BIN, "--log", os.path.join(run, "launch.log"), "--set", "scenario=stand",
                              "--set", "mode=", "--set", f"recording={recording}"],
                             stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        out, killed = [], None
        deadline = time.monotonic() + 240
        for line in p.stdout:
            out.append(line)
            m = re.search(r"\[launch\] started controller \(pid (\d+)\)", line)
            if m and killed is None:
                controller = int(m.group(1))
            # Once the chain has run 1.5 s of the stand's 5 s (the planner's progress line), kill the controller.
            t = re.search(r"\[planner\].*progress t = ([0-9.]+) s", line)
            if killed is None and t and float(t.group(1)) >= 1.5:
                os.kill(controller, signal.SIGKILL)
                killed = controller
            self.assertLess(time.monotonic(), deadline, "".join(out[-40:]))
        p.wait(timeout=30)
        text = "".join(out)
        self.assertIsNotNone(killed, text[-4000:])
        self.assertEqual(p.returncode, 1, text[-4000:])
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
        sys.path.insert(0, os.path.join(ROOT, "deploy", "analysis"))
        import analyze as A
        os.environ["TOEHOLD_BAG"] = os.path.join(BIN, "toehold-bag")
        with tempfile.TemporaryDirectory() as tmp:
            gt = A.by_tick(A.load_topic(recording, "ground_truth", tmp))
        t, z = gt["header.stamp_ns"] * 1e-9, gt["com.z"]
        at_kill = float(z[t >= 1.5][0])
        self.assertLess(abs(float(z[-1]) - at_kill), 0.01, (at_kill, float(z[-1])))


if __name__ == "__main__":
    testkit.main(Restart, {"Controller": "test_a_killed_controller_is_started_again_and_the_chain_resumes"})
