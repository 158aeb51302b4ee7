#!/usr/bin/python3
"""deploy/launch against real service processes: a crashing service ends the
launch non-zero and is named, an optional one is named and the others run on,
one with restarts left is started again;
SIGINT to the launcher ends every child, including one that ignores SIGINT
(escalation) and grandchildren."""
import os
import re
import signal
import subprocess
import sys
import tempfile
import time
import unittest

ROOT = os.environ["TOEHOLD_SOURCE_DIR"]
BIN = os.environ["TOEHOLD_BIN_DIR"]
LAUNCH = os.path.join(ROOT, "deploy", "launch")


def write_launch(text):
    f = tempfile.NamedTemporaryFile("w", suffix=".yaml", delete=False)
    f.write(text)
    f.close()
    return f.name


def alive(pid):
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split(")")[-1].split()[0] != "Z"
    except FileNotFoundError:
        return False


def group_members(pgids):
    out = []
    for d in os.listdir("/proc"):
        if d.isdigit():
            try:
                with open(f"/proc/{d}/stat") as f:
                    fields = f.read().split(")")[-1].split()
                if int(fields[2]) in pgids and fields[0] != "Z":
                    out.append(int(d))
            except (FileNotFoundError, ProcessLookupError, IndexError):
                pass
    return out


def started_pids(output):
    return {name: int(pid) for name, pid in re.findall(r"\[launch\] started (\S+) \(pid (\d+)\)", output)}


class Launch(unittest.TestCase):
    def launch(self, text, extra=()):
        path = write_launch(text)
        self.addCleanup(os.unlink, path)
        return subprocess.Popen([LAUNCH, path, "--bin-dir", BIN, *extra], stdout=subprocess.PIPE,
                                stderr=subprocess.STDOUT, text=True)

    def test_crashing_service_ends_launch_nonzero_and_is_named(self):
        p = self.launch("""
services:
  - name: estimator
    command: [toehold-estimator]
  - name: crasher
    command: [/bin/sh, -c, "sleep 1; kill -SEGV $$"]
""")
        out, _ = p.communicate(timeout=30)
        self.assertEqual(p.returncode, 1, out)
        self.assertIn("service 'crasher' exited unexpectedly (killed by SIGSEGV)", out)
        # Lines are prefixed with the service name.
        self.assertRegex(out, r"\[estimator\]\s+\[.*\] \[info\] estimator on DDS domain")
        for pid in started_pids(out).values():
            self.assertFalse(alive(pid), f"pid {pid} survived")

    def test_sigint_stops_every_child_with_escalation(self):
        p = self.launch("""
sigint_timeout: 1.0
sigterm_timeout: 1.0
services:
  - name: plant
    command: [toehold-plant]
  - name: estimator
    command: [toehold-estimator]
  - name: controller
    command: [toehold-controller]
  - name: stubborn
    command: [/bin/sh, -c, "trap '' INT TERM; echo traps set; sleep 300 & sleep 300; wait"]
""")
        # Read until all four started, the DDS services are up and the
        # stubborn one ignores SIGINT (a SIGINT before its trap killed it at
        # once, on a loaded machine).
        seen = ""
        deadline = time.monotonic() + 20
        while time.monotonic() < deadline and (seen.count("on DDS domain") < 3 or "traps set" not in seen):
            seen += p.stdout.readline()
        pids = started_pids(seen)
        self.assertEqual(set(pids), {"plant", "estimator", "controller", "stubborn"}, seen)
        p.send_signal(signal.SIGINT)
        rest, _ = p.communicate(timeout=30)
        out = seen + rest
        self.assertIn("received SIGINT", out)
        self.assertIn("stubborn still running after SIGINT: sending SIGTERM", out)
        self.assertIn("stubborn still running after SIGTERM: sending SIGKILL", out)
        # The services that honoured SIGINT exited 0; the one that had to be
        # killed makes the launch fail, by name.
        self.assertEqual(p.returncode, 1, out)
        self.assertIn("service 'stubborn' did not stop cleanly (killed by SIGKILL)", out)
        self.assertNotIn("service 'plant' did not stop cleanly", out)
        self.assertEqual(group_members(set(pids.values())), [], "processes survived the launcher")

    def test_defaults_and_when_switch_services_without_editing_the_file(self):
        text = """
defaults: {second: "1", word: hello}
services:
  - name: first
    command: [/bin/sh, -c, "echo first says {word}"]
    ends_launch: true
  - name: second
    when: "{second}"
    command: [/bin/sh, -c, "echo second runs; sleep 30"]
"""
        out, _ = self.launch(text).communicate(timeout=30)
        self.assertIn("first says hello", out)
        self.assertIn("started second", out)
        out, _ = self.launch(text, ("--set", "second=0", "--set", "word=bye")).communicate(timeout=30)
        self.assertIn("first says bye", out)
        self.assertNotIn("started second", out)
        p = self.launch(text, ("--set", "second=maybe"))
        out, _ = p.communicate(timeout=10)
        self.assertEqual(p.returncode, 2, out)
        self.assertIn("'when' expected one of", out)
        self.assertIn("got 'maybe'", out)

    def test_an_optional_service_dies_and_the_others_run_on(self):
        # The recorder's case (deploy/stacks/sim.yaml): killed mid-run, it is named at once and at the end; the
        # service that ends the launch still runs to its end; the launch exits 1 (what it produced is incomplete).
        p = self.launch("""
services:
  - name: recorder
    optional: true
    command: [/bin/sh, -c, "sleep 0.5; kill -KILL $$"]
  - name: plant
    command: [/bin/sh, -c, "sleep 2; echo plant ran to its end"]
    ends_launch: true
  - name: controller
    command: [/bin/sh, -c, "sleep 30"]
""")
        out, _ = p.communicate(timeout=30)
        self.assertEqual(p.returncode, 1, out)
        self.assertIn("ERROR: optional service 'recorder' exited unexpectedly (killed by SIGKILL); "
                      "the other services run on without it", out)
        self.assertIn("plant ran to its end", out)
        self.assertIn("service 'plant' finished; stopping the others", out)
        self.assertIn("optional service 'recorder' died during the run (killed by SIGKILL); the others ran on", out)
        self.assertNotIn("did not stop cleanly", out)
        self.assertLess(out.index("optional service 'recorder' exited"), out.index("plant ran to its end"))
        p = self.launch("services:\n  - name: x\n    command: [true]\n    optional: true\n    ends_launch: true\n")
        out, _ = p.communicate(timeout=10)
        self.assertEqual(p.returncode, 2, out)
        self.assertIn("cannot be both 'optional' and 'ends_launch'", out)

    def test_a_service_with_restarts_left_is_started_again(self):
        # The controller's case (deploy/stacks/sim.yaml): it crashes once, is started again with the same
        # command and runs on; the launch still ends as the service that ends it says, and exits 1 (a crash).
        marker = tempfile.mktemp()
        self.addCleanup(lambda: os.path.exists(marker) and os.unlink(marker))
        p = self.launch(f"""
services:
  - name: plant
    command: [/bin/sh, -c, "sleep 3; echo plant ran to its end"]
    ends_launch: true
  - name: controller
    restart: 2
    command: [/bin/sh, -c, "if [ -e {marker} ]; then echo second life TOEHOLD_RESTART=[$TOEHOLD_RESTART]; sleep 30; else echo first life TOEHOLD_RESTART=[$TOEHOLD_RESTART]; touch {marker}; sleep 0.5; kill -KILL $$; fi"]
""")
        out, _ = p.communicate(timeout=30)
        self.assertEqual(p.returncode, 1, out)
        self.assertIn("ERROR: service 'controller' exited unexpectedly (killed by SIGKILL); restarting it (1 of 2)", out)
        self.assertEqual(len(re.findall(r"\[launch\] started controller \(pid \d+\)", out)), 2, out)
        # The restarted one is told so (a robot bridge then holds damping until an operator resume).
        self.assertIn("first life TOEHOLD_RESTART=[]", out)
        self.assertIn("second life TOEHOLD_RESTART=[1]", out)
        self.assertIn("plant ran to its end", out)
        self.assertIn("service 'controller' was restarted after it died (killed by SIGKILL): exit status 1", out)
        self.assertNotIn("did not stop cleanly", out)
        # Out of restarts: the next death ends the launch as any crash does.
        p = self.launch("""
services:
  - name: plant
    command: [/bin/sh, -c, "sleep 30"]
  - name: controller
    restart: 1
    command: [/bin/sh, -c, "sleep 0.3; exit 3"]
""")
        out, _ = p.communicate(timeout=30)
        self.assertEqual(p.returncode, 1, out)
        self.assertIn("restarting it (1 of 1)", out)
        self.assertIn("ERROR: service 'controller' exited unexpectedly (exit code 3)", out)
        self.assertNotIn("restarting it (2 of", out)
        p = self.launch("services:\n  - name: x\n    command: [true]\n    restart: -1\n")
        out, _ = p.communicate(timeout=10)
        self.assertEqual(p.returncode, 2, out)
        self.assertIn("'restart' expected a count of restarts >= 0, got -1", out)

    def test_malformed_launch_file_is_refused(self):
        p = self.launch("services:\n  - name: x\n    comand: [true]\n")
        out, _ = p.communicate(timeout=10)
        self.assertEqual(p.returncode, 2, out)
        self.assertIn("unknown key 'comand'", out)


if __name__ == "__main__":
    unittest.main(verbosity=2)
