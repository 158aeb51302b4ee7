#!/usr/bin/python3
"""DDS Security (issue 13 item 5): deploy/secure/make-pki makes a CA, an
identity per service and the signed governance and permissions; the stack
runs with TOEHOLD_DDS_SECURITY (deploy/run --secure) in lockstep on
walk_flat, recorded. While it walks, toehold-intruder (built from idl/ only)
tries to read toehold/robot_state and to drive the robot on
toehold/joint_command, as

  no_credentials   a participant with Cyclone's plain loopback configuration;
  foreign_ca       a "controller" whose certificate, governance and
                   permissions come from another CA (make-pki --ca-name);
  monitor          the stack's own CA's monitor identity, whose permissions
                   read toehold/service_status only;
  stolen_key       the stack's controller identity itself: the control that
                   the intruder does reach a secure stack it holds the keys of.

Judged: the first three neither match a stack reader or writer nor read a
state (the monitor's reader and writer are refused outright), the fourth
reads states; the walk is the plain stack's, metric for metric (toehold-sim's
run, which sim_matches_stack holds equal to the stack's); the recorder
recorded the secure stack.

    test_secure.py Walk
"""
import json
import os
import subprocess
import sys
import tempfile
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import testkit  # noqa: E402

ROOT = testkit.ROOT

SCENARIO = "walk_flat"
MAKE_PKI = os.path.join(ROOT, "deploy", "secure", "make-pki")
LOOPBACK = "file://" + os.path.join(ROOT, "deploy", "cyclonedds", "loopback.xml")
INTRUDE_S = 2.0          # s each intruder tries
ACCESS_CONTROL_MAX_DOMAIN = 230  # the largest domain id Cyclone's access control parses


class Secure(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.mkdtemp(prefix="toehold-secure-")
        self.domain = int(os.environ.get("TOEHOLD_DOMAIN", "0"))
        self.assertLessEqual(self.domain, ACCESS_CONTROL_MAX_DOMAIN, "governance covers domains 0-230 only")
        self.pki = os.path.join(self.dir, "pki")
        self.foreign = os.path.join(self.dir, "foreign")
        for d, extra in ((self.pki, []), (self.foreign, ["--ca-name", "Intruder CA"])):
            r = subprocess.run([MAKE_PKI, d] + extra, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                               timeout=120)
            self.assertEqual(r.returncode, 0, r.stdout)

    def intrude(self, fragment):
        env = dict(os.environ, CYCLONEDDS_URI=LOOPBACK + ("," + fragment if fragment else ""))
        env.pop("TOEHOLD_DDS_SECURITY", None)
        r = subprocess.run([os.path.join(testkit.BIN, "toehold-intruder"), "--seconds", str(INTRUDE_S)],
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env, timeout=60)
        self.assertEqual(r.returncode, 0, r.stderr[-2000:])
        return json.loads(r.stdout)

    def test_walk(self):
        recording = os.path.join(self.dir, "recording.mcap")
        launch = testkit.launch_stack(self, self.dir, SCENARIO, recording,
                                      env=dict(os.environ, TOEHOLD_DDS_SECURITY=self.pki))
        self.assertIn("DDS Security as 'controller'", testkit.launch_output(self.dir))
        got = {
            "no_credentials": self.intrude(None),
            "foreign_ca": self.intrude("file://" + os.path.join(self.foreign, "controller.xml")),
            "monitor": self.intrude("file://" + os.path.join(self.pki, "monitor.xml")),
            "stolen_key": self.intrude("file://" + os.path.join(self.pki, "controller.xml")),
        }
        print(json.dumps(got, indent=1), flush=True)
        self.assertEqual(launch.wait(timeout=240), 0, testkit.launch_output(self.dir)[-4000:])
        for who in ("no_credentials", "foreign_ca", "monitor"):
            g = got[who]
            with self.subTest(intruder=who):
                self.assertEqual(g["robot_state_writers_matched"], 0, g)
                self.assertEqual(g["robot_states_read"], 0, g)
                self.assertEqual(g["joint_command_readers_matched"], 0, g)
        self.assertEqual(got["monitor"]["robot_state_reader"], "refused: Not Allowed By Security")
        self.assertEqual(got["monitor"]["joint_command_writer"], "refused: Not Allowed By Security")
        for who in ("no_credentials", "foreign_ca"):
            self.assertGreater(got[who]["joint_commands_written"], 100, got[who])  # it tried, nobody heard
        self.assertGreater(got["stolen_key"]["robot_states_read"], 100, got["stolen_key"])
        self.assertGreater(got["stolen_key"]["robot_state_writers_matched"], 0, got["stolen_key"])
        # The walk, recorded, is the plain stack's.
        secure = testkit.analyze_run(self, self.dir, SCENARIO)
        plain, _ = testkit.run_sim(self, SCENARIO, keep_recording=False)
        self.assertFalse(secure["fell"], secure)
        self.assertEqual(secure["steps_completed"], 10, secure)
        testkit.assert_same_run(self, secure, plain)


if __name__ == "__main__":
    testkit.main(Secure, {"Walk": "test_walk"})
