#!/usr/bin/python3
"""The stack under fuzz (issue 13): deploy/launch runs the `stand` stack in
lockstep on this test's domain, with the recorder, while toehold-fuzz (built
from idl/ only) publishes 10 000 seeded samples on every topic a service
reads: NaN and Inf, garbage, boundary values, stale and replayed ticks, forged
ones (see tests/fuzz/toehold_fuzz.cpp). A real operator command (a STOP
stamped 4.9 s) goes out during the fuzz.

Judged from the recording (`toehold-bag export`; the fuzzer writes its
samples with 1970 source timestamps, so publish_time tells them from the
stack's): every service ran to the normal end and exited cleanly; no output of
the stack's own services carries a NaN or an Inf; the robot stood, its ground
truth tick for tick the unfuzzed run's (toehold-sim, the same steps in one
process, which sim_matches_stack_* hold equal to the stack), no link but the
feet touching the ground; every service's refusals are in its service_status;
the operator's STOP was still taken at 4.9 s.

    test_fuzz.py Stand
"""
import csv
import json
import math
import os
import signal
import subprocess
import sys
import tempfile
import time
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import testkit  # noqa: E402

BAG = os.path.join(testkit.BIN, "toehold-bag")
SCENARIO = "stand"
TICKS = 5000              # the scenario's 5 s at 1 kHz
SAMPLES = 10000           # per attacked topic
SEED = 1
FUZZ_START, FUZZ_END = 100, 4500   # ticks the samples are spread over
FUZZ_STAMP_LIMIT = 10**18          # ns: the fuzzer's source timestamps are in 1970, the stack's now
OPERATOR_STOP_AT = 4.9             # s: the real operator's command, sent during the fuzz
STAND_TOL = 0.02                   # m: the fuzzed run's final pelvis and CoM heights against the unfuzzed run's
# Topics the stack's own services write (the outputs judged), and the services that read attacked topics.
OUTPUTS = ("robot_state", "ground_truth", "estimator_state", "planner_reference", "joint_command",
           "controller_diagnostics", "service_status")
INPUT_TOPICS = ("toehold/robot_state", "toehold/estimator_state", "toehold/planner_reference", "toehold/joint_command",
                "toehold/operator_command", "toehold/sim/perturbation")
REFUSING_SERVICES = ("estimator", "planner", "controller", "plant")

csv.field_size_limit(1 << 30)


def read_csv(path):
    # latin-1: fuzzed strings are bytes, not UTF-8.
    with open(path, encoding="latin-1", newline="") as f:
        return list(csv.DictReader(f))


def export(recording, topic, out):
    subprocess.run([BAG, "export", recording, "--topic", "toehold/" + topic, "-o", out], check=True,
                   stderr=subprocess.DEVNULL, timeout=120)
    return read_csv(out)


def non_finite(row):
    """The first field of a CSV row that is a number but not a finite one, or None."""
    for k, v in row.items():
        try:
            x = float(v)
        except (TypeError, ValueError):
            continue
        if not math.isfinite(x):
            return k, v
    return None


class Fuzz(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.mkdtemp(prefix="toehold-fuzz-")

    def launch_output(self):
        return testkit.launch_output(self.dir)

    def start_stack(self, recording):
        # The plant's tick 0 waits for the estimator's and the recorder's readers; the fuzzer's
        # could be counted as one of them, so it starts once the plant ticks.
        return testkit.launch_stack(self, self.dir, SCENARIO, recording)

    def test_stand_under_fuzz(self):
        t0 = time.time()
        reference = os.path.join(self.dir, "unfuzzed.mcap")
        sim = subprocess.run([os.path.join(testkit.BIN, "toehold-sim"), "--scenario", SCENARIO, "-o", reference,
                              "--log-level", "error"], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                             timeout=120)
        self.assertEqual(sim.returncode, 0, sim.stdout[-3000:])

        recording = os.path.join(self.dir, "recording.mcap")
        launch = self.start_stack(recording)
        fuzz = subprocess.Popen([os.path.join(testkit.BIN, "toehold-fuzz"), "--seed", str(SEED), "--samples", str(SAMPLES),
                                 "--start-tick", str(FUZZ_START), "--end-tick", str(FUZZ_END)],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        # --stay: the command stays on offer (transient-local) to a reader that matches late.
        operator = subprocess.Popen([os.path.join(testkit.BIN, "toehold-operator"), "--stop-at", str(OPERATOR_STOP_AT),
                                     "--wait-readers", "3", "--stay"], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                    text=True)
        self.addCleanup(lambda: operator.poll() is not None or (operator.kill(), operator.wait()))
        out, err = fuzz.communicate(timeout=150)
        summary = json.loads(out) if out.strip().startswith("{") else {}
        print(json.dumps(summary, indent=1), flush=True)
        self.assertEqual(fuzz.returncode, 0, f"toehold-fuzz: {err[-2000:]} {out[-3000:]}")
        self.assertFalse(summary["stalled"], f"the stack stopped ticking at {summary['live_tick']['last']}")
        launch_rc = launch.wait(timeout=120)
        output = self.launch_output()
        operator.send_signal(signal.SIGINT)
        operator_out = operator.communicate(timeout=30)[0]
        self.assertEqual(operator.returncode, 0, operator_out[-2000:])
        run_wall = time.time() - t0

        # Every service to the normal end: the plant's (ends_launch), the others stopped cleanly.
        self.assertEqual(launch_rc, 0, output[-4000:])
        self.assertNotIn("exited unexpectedly", output)
        self.assertIn(f"stopped at tick {TICKS}", output)

        # What was sent: at least SAMPLES on each topic, and a service (and the recorder) read each input topic.
        for topic, t in summary["topics"].items():
            self.assertGreaterEqual(t["sent"], SAMPLES, topic)
            self.assertGreaterEqual(t["matched_readers"], 2 if topic in INPUT_TOPICS else 1, topic)
        self.assertEqual(set(INPUT_TOPICS) - set(summary["topics"]), set(), "an input topic was not attacked")

        # The recording: the stack's samples and the fuzzer's apart.
        tables, fuzzed = {}, {}
        for topic in OUTPUTS:
            rows = export(recording, topic, os.path.join(self.dir, topic + ".csv"))
            tables[topic] = [r for r in rows if int(r["publish_time_ns"]) >= FUZZ_STAMP_LIMIT]
            fuzzed[topic] = len(rows) - len(tables[topic])
        for topic in ("operator_command", "sim/perturbation"):
            rows = export(recording, topic, os.path.join(self.dir, topic.replace("/", "_") + ".csv"))
            fuzzed[topic] = sum(int(r["publish_time_ns"]) < FUZZ_STAMP_LIMIT for r in rows)
        print("fuzz samples past Cyclone's deserializer (recorded): " + json.dumps(fuzzed), flush=True)
        # A per-tick stream's topic holds its source's samples only, as the services took them: the fuzzer's, a
        # second writer's, are on "<topic>/second_writer" (so deploy/analyze reads what the robot did).
        for topic in ("robot_state", "estimator_state", "planner_reference", "joint_command"):
            self.assertEqual(fuzzed[topic], 0, f"{topic}: a second writer's samples among the source's")
            second = export(recording, topic + "/second_writer", os.path.join(self.dir, topic + "_second.csv"))
            self.assertGreater(len(second), SAMPLES // 2, f"{topic}/second_writer")
            self.assertEqual(sum(int(r["publish_time_ns"]) >= FUZZ_STAMP_LIMIT for r in second), 0,
                             f"{topic}/second_writer: the stack's own samples there")

        # No NaN or Inf on any output of the stack's own services; every tick answered.
        for topic in OUTPUTS:
            for r in tables[topic]:
                bad = non_finite(r)
                self.assertIsNone(bad, f"{topic} tick {r.get('header.tick')}: {bad}")
        # Every tick the plant stepped on answered (the last state, of tick TICKS, may be answered too), no
        # other. The recording of a stream may start a few ticks late (the recorder matches the estimator's,
        # planner's and controller's writers while the plant starts; the planner has nothing for tick 0),
        # but long before the fuzz.
        firsts = {}
        for topic in ("robot_state", "ground_truth", "estimator_state", "planner_reference", "joint_command"):
            ticks = {int(r["header.tick"]) for r in tables[topic]}
            first = firsts[topic] = min(ticks)
            self.assertLess(first, FUZZ_START // 2, f"{topic}: recorded from tick {first}")
            self.assertEqual(set(range(first, TICKS)) - ticks, set(), f"{topic}: ticks missing")
            self.assertEqual(ticks - set(range(TICKS + 1)), set(), f"{topic}: ticks the plant never had")
        print(f"first tick recorded: {firsts}", flush=True)
        modes = {}
        for r in tables["joint_command"]:
            modes[r["mode"]] = modes.get(r["mode"], 0) + 1
        print(f"joint_command modes: {modes}", flush=True)

        # The robot stood: the ground truth is the unfuzzed run's, tick for tick.
        unfuzzed = {int(r["header.tick"]): r for r in export(reference, "ground_truth",
                                                              os.path.join(self.dir, "unfuzzed_ground_truth.csv"))}
        truth = {}
        for r in tables["ground_truth"]:
            truth.setdefault(int(r["header.tick"]), r)  # the plant's re-sent samples are the same
        fields = [c for c in unfuzzed[0] if c not in ("log_time_ns", "publish_time_ns")]
        for k in sorted(truth):
            diff = [c for c in fields if truth[k][c] != unfuzzed[k][c]]
            self.assertEqual(diff, [], f"tick {k}: the fuzzed run's ground truth differs from the unfuzzed run's in "
                             f"{diff[:5]}: {[(truth[k][c], unfuzzed[k][c]) for c in diff[:3]]}")
        end, end0, start = truth[TICKS], unfuzzed[TICKS], truth[0]
        for c in ("pelvis.position.z", "com.z"):
            self.assertLess(abs(float(end[c]) - float(end0[c])), STAND_TOL, c)
        print(f"pelvis height {float(start['pelvis.position.z']):.4f} -> {float(end['pelvis.position.z']):.4f} m, "
              f"CoM height {float(start['com.z']):.4f} -> {float(end['com.z']):.4f} m "
              f"(the stand settles from 6 cm above the planner's CoM height)", flush=True)
        self.assertEqual(max(int(r["non_foot_contact_count"]) for r in truth.values()), 0, "a link but the feet touched")

        # The refusals are counted in each service's status.
        last = {}
        for r in tables["service_status"]:
            last[r["service"].strip('"')] = r
        refused = {s: int(last[s]["rejected_inputs"]) for s in REFUSING_SERVICES if s in last}
        print(f"refused, from each service's last recorded status: {refused}", flush=True)
        for s in REFUSING_SERVICES:
            self.assertGreater(refused.get(s, 0), SAMPLES // 2, f"{s}: its refusals are not in service_status")
        # The real operator's command, sent into a queue the fuzzer keeps filling, still taken at its time.
        self.assertIn(f"t = {OPERATOR_STOP_AT:.3f} s: stop: already in halt", output)
        print(f"wall time {run_wall:.1f} s to the stack's end, {time.time() - t0:.1f} s with the checks", flush=True)


if __name__ == "__main__":
    testkit.main(Fuzz, {"Stand": "test_stand_under_fuzz"})
