#!/usr/bin/python3
"""The recorder decoupled from the stack it records (issue 13): deploy/launch
runs the `stand` stack in lockstep (deploy/stacks/sim.yaml) while its recorder is

  Stalled   stopped (SIGSTOP) for 2 s mid-run, then continued;
  Slow      slow throughout (--write-delay-us 2000: at most 500 messages/s,
            a sixth of what the stack publishes), with --history-depth 100;
  DiskFull  writing onto a full disk: a 2 MiB tmpfs made for the test (root),
            else a 2 MiB RLIMIT_FSIZE (the write fails with EFBIG instead);
  Killed    killed (SIGKILL) mid-run.

A second recorder, the watcher (robot_state and service_status, on the normal
disk), sees every tick and when it came. Each case checks that every control
service runs to the scenario's end and exits cleanly, that the ticks go on at
their pace with no pause of half a second (a writer the recorder held back
would wait its max_blocking_time, 1 s, then fail), and what the recorder says
it lost: in its toehold.recorder record, each topic's dropped samples equal
the gaps in the recorded header.seq, and deploy/analyze counts them as the
recording's losses, not as ticks the plant stepped uncommanded (Slow); after a write error, the file reads
(toehold-bag) and the recorder reported FAULT in its service_status.

    test_recorder_stack.py Stalled | Slow | DiskFull | Killed
"""
import csv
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

import yaml

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import testkit  # noqa: E402

BAG = os.path.join(testkit.BIN, "toehold-bag")
RECORDER = os.path.join(testkit.BIN, "toehold-recorder")
SCENARIO = "stand"
TICKS = 5000                 # the scenario's 5 s at 1 kHz
PER_TICK = ("robot_state", "ground_truth", "estimator_state", "planner_reference", "joint_command",
            "controller_diagnostics")
MAX_PAUSE_S = 0.5            # between two ticks, anywhere in the run
STALL_S = 2.0                # the stack runs its 5000 ticks in about 4 s here
STALL_AFTER_S = 0.5
WRITE_DELAY_US = 2000
SMALL_DISK = 2 << 20         # bytes
ROBOT_STATE_RECORDED = r"Topic: toehold/robot_state\s+\|.*\| Count:\s+[1-9]"

csv.field_size_limit(1 << 30)


def export(recording, topic, out):
    subprocess.run([BAG, "export", recording, "--topic", "toehold/" + topic, "-o", out], check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, timeout=120)
    with open(out, encoding="latin-1", newline="") as f:
        return list(csv.DictReader(f))


class RecorderStack(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.mkdtemp(prefix="toehold-recstack-")
        self.addCleanup(shutil.rmtree, self.dir, True)

    # ------------------------------------------------------------ running

    def output(self):
        return testkit.launch_output(self.dir)

    def stack_file(self, recorder_args=(), wrap=()):
        """sim.yaml with the recorder's command given extra arguments (and run under `wrap`)."""
        with open(os.path.join(testkit.ROOT, "deploy", "stacks", "sim.yaml")) as f:
            doc = yaml.safe_load(f)
        rec = next(s for s in doc["services"] if s["name"] == "recorder")
        rec["command"] = list(wrap) + [RECORDER] + rec["command"][1:] + list(recorder_args)
        path = os.path.join(self.dir, "stack.yaml")
        with open(path, "w") as f:
            yaml.safe_dump(doc, f)
        return path

    def start(self, stack, recording):
        """The watcher, then the stack; returns (launch, watcher, the stack recorder's pid) once the plant ticks."""
        self.watch = os.path.join(self.dir, "watch.mcap")
        # Deep enough never to drop (the whole run's samples of both topics): a
        # watcher starved of CPU by tests running beside it lost 413 ticks in a
        # clean-clone CI run with the default depth of 1000.
        watcher = subprocess.Popen([RECORDER, "-o", self.watch, "--topics", "toehold/robot_state,toehold/service_status",
                                    "--history-depth", "100000"],
                                   stdout=open(os.path.join(self.dir, "watch.log"), "w"), stderr=subprocess.STDOUT)
        self.addCleanup(lambda: watcher.poll() is not None or (watcher.kill(), watcher.wait()))
        # The plant's tick 0 waits for three robot_state readers: the estimator, the recorder, the watcher.
        launch = testkit.launch_stack(self, self.dir, SCENARIO, recording, stack=stack, sets=("state_readers=3",),
                                      log=False)
        pid = int(re.search(r"\[launch\] started recorder \(pid (\d+)\)", self.output()).group(1))
        return launch, watcher, pid

    def finish(self, launch, watcher):
        """Waits for the stack's end and stops the watcher; returns the launch's exit status and output."""
        try:
            rc = launch.wait(timeout=200)
        except subprocess.TimeoutExpired:
            self.fail(f"the stack did not end: {self.output()[-3000:]}")
        watcher.send_signal(signal.SIGINT)
        self.assertEqual(watcher.wait(timeout=60), 0, "the watcher")
        out = self.output()
        self.assertIn("service 'plant' finished; stopping the others", out)
        for name in ("plant", "estimator", "planner", "operator", "controller"):
            self.assertNotIn(f"service '{name}' did not stop cleanly", out)
            self.assertNotIn(f"service '{name}' exited unexpectedly", out)
        return rc, out

    # ------------------------------------------------------------ judging

    def ticks(self):
        """(wall time ns, tick) of the first robot_state sample of every tick the watcher got, in tick order
        (the plant repeats tick 0 until the chain answers it); no tick missing. The wall time is the
        sample's source timestamp, when the plant published it, not when the watcher got it: a watcher
        starved of CPU by tests beside it received a burst after 1.1 s in a clean-clone CI run."""
        rows = export(self.watch, "robot_state", os.path.join(self.dir, "watch_rs.csv"))
        first = {}
        for r in rows:
            first.setdefault(int(r["header.tick"]), int(r["publish_time_ns"]))
        got = sorted(first.items())
        ticks = [t for t, _ in got]
        self.assertEqual(ticks, list(range(ticks[0], ticks[0] + len(ticks))), "a tick missing or repeated")
        self.assertGreaterEqual(len(ticks), TICKS, f"the stack did not run to the scenario's end: the watcher got "
                                                   f"ticks {ticks[0]}..{ticks[-1]}\n{self.output()[-3000:]}")
        return [(w, t) for t, w in got]

    def pace(self, ticks, begin_ns, end_ns):
        n = sum(1 for w, _ in ticks if begin_ns <= w < end_ns)
        return n / ((end_ns - begin_ns) * 1e-9)

    def max_pause(self, ticks):
        """The longest wall time between two ticks after the first (tick 0 waits for the chain to start)."""
        return max((b[0] - a[0]) * 1e-9 for a, b in zip(ticks[1:], ticks[2:]))

    def recorder_record(self, recording):
        """toehold-bag info's view of the recorder's record: (info, recorded, dropped by topic, ended) or None."""
        info = subprocess.run([BAG, "info", recording], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                              timeout=60)
        self.assertEqual(info.returncode, 0, info.stdout)
        m = re.search(r"^Recorder:\s+(\d+) recorded, (\d+) dropped; ended: (.*)$", info.stdout, re.M)
        if not m:
            return info.stdout, None, None, None
        d = re.search(r"^Dropped:\s+(.*)$", info.stdout, re.M)
        dropped = {t: int(n) for t, n in re.findall(r"toehold/(\S+) (\d+)", d.group(1))} if d else {}
        self.assertEqual(sum(dropped.values()), int(m.group(2)), info.stdout)
        return info.stdout, int(m.group(1)), dropped, m.group(3)

    def seq_gaps(self, recording, topic):
        """Samples missing from the recording by each writer's header.seq (writers: service and pid for status)."""
        rows = export(recording, topic, os.path.join(self.dir, f"{topic}.csv"))
        writers = {}
        for r in rows:
            key = (r.get("service"), r.get("pid")) if topic == "service_status" else None
            writers.setdefault(key, []).append(int(r["header.seq"]))
        gaps = 0
        for seqs in writers.values():
            self.assertEqual(seqs, sorted(seqs), f"{topic}: a writer's samples out of order")
            gaps += seqs[-1] - seqs[0] + 1 - len(set(seqs))
        return gaps, len(rows)

    def check_drops_counted(self, recording):
        info, recorded, dropped, ended = self.recorder_record(recording)
        self.assertIsNotNone(recorded, f"no toehold.recorder record:\n{info}")
        print(f"recorder: {recorded} recorded, dropped {dropped or 'nothing'}; ended: {ended}", flush=True)
        for topic in PER_TICK + ("service_status",):
            gaps, n = self.seq_gaps(recording, topic)
            self.assertEqual(dropped.get(topic, 0), gaps, f"{topic}: the recorder's count against the seq gaps "
                                                          f"of the {n} samples in the file")
        return dropped, ended

    def recorder_status(self, pid):
        """The stack recorder's service_status samples, as the watcher recorded them."""
        return [r for r in export(self.watch, "service_status", os.path.join(self.dir, "status.csv"))
                if r["service"] == "recorder" and int(r["pid"]) == pid]

    def check_status_reports(self, pid, dropped):
        status = self.recorder_status(pid)
        overruns = max(int(r["overruns"]) for r in status)
        details = [r["detail"] for r in status if r["detail"].startswith("dropped ")]
        print(f"the recorder's service_status: overruns {overruns}, e.g. '{details[-1] if details else ''}'", flush=True)
        self.assertEqual(overruns, sum(dropped.values()), "service_status overruns: the samples not recorded")
        self.assertTrue(details, "no 'dropped ...' detail in the recorder's service_status")
        self.assertIn("robot_state", details[-1])

    # ------------------------------------------------------------ cases

    def test_stalled(self):
        # A 1 s history (the default keeps 10 s): the 2 s stall must overflow it.
        launch, watcher, pid = self.start(self.stack_file(("--history-depth", "1000")), os.path.join(self.dir, "recording.mcap"))
        time.sleep(STALL_AFTER_S)
        os.kill(pid, signal.SIGSTOP)
        t_stop = time.time_ns()
        time.sleep(STALL_S)
        os.kill(pid, signal.SIGCONT)
        t_cont = time.time_ns()
        rc, out = self.finish(launch, watcher)
        self.assertEqual(rc, 0, out[-3000:])
        ticks = self.ticks()
        before, during = self.pace(ticks, ticks[0][0], t_stop), self.pace(ticks, t_stop, t_cont)
        after = self.pace(ticks, t_cont, ticks[-1][0] + 1)
        pause = self.max_pause(ticks)
        print(f"ticks/s before the stall {before:.0f}, during it {during:.0f}, after it {after:.0f}; "
              f"longest pause between ticks {pause * 1e3:.1f} ms", flush=True)
        self.assertGreater(during, 0.5 * before, "the stack slowed down while the recorder was stopped")
        self.assertLess(pause, MAX_PAUSE_S)
        dropped, ended = self.check_drops_counted(os.path.join(self.dir, "recording.mcap"))
        self.assertEqual(ended, "stopped")
        self.assertGreater(dropped.get("robot_state", 0), 0, "stopped for seconds and nothing dropped?")
        self.check_status_reports(pid, dropped)

    def test_slow(self):
        stack = self.stack_file(("--write-delay-us", str(WRITE_DELAY_US), "--history-depth", "100"))
        launch, watcher, pid = self.start(stack, os.path.join(self.dir, "recording.mcap"))
        rc, out = self.finish(launch, watcher)
        self.assertEqual(rc, 0, out[-3000:])
        ticks = self.ticks()
        pace = self.pace(ticks, ticks[0][0], ticks[-1][0] + 1)
        # Held back by the recorder, the chain could go no faster than it writes: six messages a tick.
        held_back = 1e6 / WRITE_DELAY_US / len(PER_TICK)
        pause = self.max_pause(ticks)
        print(f"ticks/s {pace:.0f} (a chain held back by this recorder: at most {held_back:.0f}); "
              f"longest pause between ticks {pause * 1e3:.1f} ms", flush=True)
        self.assertGreater(pace, 2 * held_back)
        self.assertLess(pause, MAX_PAUSE_S)
        dropped, ended = self.check_drops_counted(os.path.join(self.dir, "recording.mcap"))
        self.assertEqual(ended, "stopped")
        for topic in PER_TICK:
            self.assertGreater(dropped.get(topic, 0), 0, f"{topic}: a recorder this slow must drop")
        self.check_status_reports(pid, dropped)
        self.assertRegex(out, r"\[recorder\].*fell behind, \d+ samples not recorded so far")
        self.check_analysis(os.path.join(self.dir, "recording.mcap"), dropped)

    def check_analysis(self, recording, dropped):
        """deploy/analyze on a recording that lost samples: the lockstep plant stepped every tick with its
        command, so a command the recorder lost is not a missed tick; the losses are metrics.json's
        samples_not_recorded, the recorder's own count."""
        r = subprocess.run([os.path.join(testkit.ROOT, "deploy", "analyze"), recording, "--out", self.dir,
                            "--no-plots", "--quiet"], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                           timeout=300)
        self.assertEqual(r.returncode, 0, r.stdout)
        with open(os.path.join(self.dir, "metrics.json")) as f:
            m = json.load(f)
        print(f"deploy/analyze: missed_ticks {m['missed_ticks']}, samples_not_recorded {m['samples_not_recorded']}",
              flush=True)
        self.assertEqual(m["samples_not_recorded"], sum(dropped.values()), m)
        self.assertEqual(m["missed_ticks"], 0, m)

    def test_disk_full(self):
        small = os.path.join(self.dir, "small")
        os.mkdir(small)
        mounted = os.geteuid() == 0 and subprocess.run(
            ["mount", "-t", "tmpfs", "-o", f"size={SMALL_DISK}", "toehold-test-full", small],
            stdout=subprocess.PIPE, stderr=subprocess.STDOUT).returncode == 0
        if mounted:
            self.addCleanup(subprocess.run, ["umount", small])
            wrap, error = (), "No space left on device"
            print(f"a {SMALL_DISK >> 20} MiB tmpfs at {small}", flush=True)
        else:
            wrap, error = ("/usr/bin/prlimit", f"--fsize={SMALL_DISK}"), "File too large"
            print(f"no tmpfs (not root, or mount refused): a {SMALL_DISK >> 20} MiB RLIMIT_FSIZE stands in for the "
                  f"full disk (EFBIG)", flush=True)
        recording = os.path.join(small, "recording.mcap")
        launch, watcher, pid = self.start(self.stack_file(wrap=wrap), recording)
        rc, out = self.finish(launch, watcher)
        # The recording ended early: the recorder exits 5, the launch 1; the control services ran to the end.
        self.assertEqual(rc, 1, out[-3000:])
        self.assertIn("service 'recorder' did not stop cleanly (exit code 5)", out)
        self.assertRegex(out, r"\[recorder\].*" + re.escape(error) + r".*the recording stops here")
        ticks = self.ticks()
        pause = self.max_pause(ticks)
        print(f"ticks/s {self.pace(ticks, ticks[0][0], ticks[-1][0] + 1):.0f}; longest pause between ticks "
              f"{pause * 1e3:.1f} ms", flush=True)
        self.assertLess(pause, MAX_PAUSE_S)
        # The file reads, every message of it.
        size = os.path.getsize(recording)
        self.assertLessEqual(size, SMALL_DISK)
        info, recorded, dropped, ended = self.recorder_record(recording)
        print(info, flush=True)
        counts = {t: int(n) for t, n in re.findall(r"Topic: toehold/(\S+)\s+\|.*?\| Count:\s+(\d+)", info)}
        self.assertGreater(counts.get("robot_state", 0), 0, info)
        rows = export(recording, "robot_state", os.path.join(self.dir, "rs.csv"))
        self.assertEqual(len(rows), counts["robot_state"])
        if "indexed summary" in info:
            self.assertIsNotNone(recorded, "closed with its summary, and the record saying why")
            self.assertTrue(ended.startswith("write error: ") and error in ended, ended)
            self.check_drops_counted(recording)
        else:
            self.assertIn("Recovered:", info)
        # The recorder said so in its service_status (the watcher recorded it).
        status = self.recorder_status(pid)
        faults = [r for r in status if r["state"] in ("SERVICE_FAULT", "3")]
        self.assertTrue(faults, [r["state"] + " " + r["detail"] for r in status])
        self.assertIn(error, faults[0]["detail"])
        print(f"{size} bytes on the full disk; the recorder's status: {faults[0]['detail']}", flush=True)

    def test_killed(self):
        recording = os.path.join(self.dir, "recording.mcap")
        launch, watcher, pid = self.start(self.stack_file(), recording)
        time.sleep(STALL_AFTER_S)
        # Killed once a chunk of robot_state is on disk (chunks close by size and
        # after --chunk-seconds, 1 s): a fixed 0.5 s killed it before its first
        # chunk in a CI run where the stack ticked at 242/s, and the file then
        # held nothing to recover. The kill must still fall mid-run.
        deadline = time.time() + 30
        while not re.search(ROBOT_STATE_RECORDED, self.recorder_record(recording)[0]):
            self.assertIsNone(launch.poll(), f"the stack ended before its recorder wrote a chunk: {self.output()[-3000:]}")
            self.assertLess(time.time(), deadline, "the recorder wrote no chunk of robot_state in 30 s")
            time.sleep(0.05)
        self.assertIsNone(launch.poll(), "the stack ended before the kill")
        os.kill(pid, signal.SIGKILL)
        t_kill = time.time_ns()
        rc, out = self.finish(launch, watcher)
        # The others ran to the end; the launch names the recorder's death and exits 1 (the recording is cut short).
        self.assertEqual(rc, 1, out[-3000:])
        self.assertIn("ERROR: optional service 'recorder' exited unexpectedly (killed by SIGKILL); "
                      "the other services run on without it", out)
        self.assertIn("optional service 'recorder' died during the run (killed by SIGKILL); the others ran on", out)
        ticks = self.ticks()
        before, after = self.pace(ticks, ticks[0][0], t_kill), self.pace(ticks, t_kill, ticks[-1][0] + 1)
        pause = self.max_pause(ticks)
        print(f"ticks/s before the kill {before:.0f}, after it {after:.0f}; longest pause between ticks "
              f"{pause * 1e3:.1f} ms", flush=True)
        self.assertGreater(after, 0.5 * before)
        self.assertLess(pause, MAX_PAUSE_S)
        info, _, _, _ = self.recorder_record(recording)
        self.assertIn("Recovered:", info)
        self.assertRegex(info, ROBOT_STATE_RECORDED)


if __name__ == "__main__":
    testkit.main(RecorderStack, {"Stalled": "test_stalled", "Slow": "test_slow", "DiskFull": "test_disk_full",
                                 "Killed": "test_killed"})
