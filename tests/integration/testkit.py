"""What the Python integration tests share: running a scenario on
toehold-sim with deploy/analyze, and picking one test case from the command
line (CTest runs each case as its own test)."""
import concurrent.futures
import csv
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
import unittest

ROOT = os.environ["TOEHOLD_SOURCE_DIR"]
BIN = os.environ["TOEHOLD_BIN_DIR"]


def analyze_run(test, run, scenario):
    """deploy/analyze on run/recording.mcap (no plots) -> metrics.json as a dict."""
    env = dict(os.environ, TOEHOLD_BAG=os.path.join(BIN, "toehold-bag"))
    a = subprocess.run([os.path.join(ROOT, "deploy", "analyze"), run, "--scenario", scenario, "--quiet", "--no-plots"],
                       stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env, timeout=240)
    test.assertEqual(a.returncode, 0, a.stdout)
    with open(os.path.join(run, "metrics.json")) as f:
        return json.load(f)


def run_sim(test, scenario, sets=(), keep_recording=True, args=()):
    """toehold-sim on `scenario` with --set overrides and more options (`args`), analysed: (metrics, run dir)."""
    run = tempfile.mkdtemp(prefix=f"toehold-sim-{scenario}-")
    cmd = [os.path.join(BIN, "toehold-sim"), "--scenario", scenario, "-o", os.path.join(run, "recording.mcap"),
           "--log-level", "error"]
    for s in sets:
        cmd += ["--set", s]
    cmd += list(args)
    sim = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=300)
    test.assertEqual(sim.returncode, 0, sim.stdout[-4000:])
    m = analyze_run(test, run, scenario)
    if not keep_recording:
        os.remove(os.path.join(run, "recording.mcap"))
    print(f"toehold-sim {scenario} {' '.join(list(sets) + list(args))}: {json.dumps(m)}", flush=True)
    return m, run


def launch_output(run_dir):
    """What launch_stack's deploy/launch printed so far (run_dir/launch.out)."""
    with open(os.path.join(run_dir, "launch.out"), encoding="latin-1") as f:
        return f.read()


def launch_stack(test, run_dir, scenario, recording, stack=None, sets=(), env=None, log=True):
    """deploy/launch of `stack` (default sim.yaml) for `scenario` in lockstep, recording to `recording`, its
    output to run_dir/launch.out (and run_dir/launch.log with `log`), more --set NAME=VALUE in `sets`, the
    environment `env` (default this one's). Returns the Popen once the plant ticks (its tick 0's command
    taken); a launch still running at the test's end is stopped with SIGINT."""
    cmd = [os.path.join(ROOT, "deploy", "launch"), stack or os.path.join(ROOT, "deploy", "stacks", "sim.yaml"),
           "--bin-dir", BIN]
    if log:
        cmd += ["--log", os.path.join(run_dir, "launch.log")]
    cmd += ["--set", f"scenario={scenario}", "--set", "mode=", "--set", f"recording={recording}"]
    for v in sets:
        cmd += ["--set", v]
    launch = subprocess.Popen(cmd, stdout=open(os.path.join(run_dir, "launch.out"), "w"), stderr=subprocess.STDOUT,
                              env=env)
    test.addCleanup(lambda: launch.poll() is not None or (launch.send_signal(signal.SIGINT), launch.wait(timeout=60)))
    deadline = time.time() + 60
    while "valid joint_command again at tick 0" not in launch_output(run_dir):
        if launch.poll() is not None or time.time() > deadline:
            test.fail(f"the stack did not start: {launch_output(run_dir)[-3000:]}")
        time.sleep(0.02)
    return launch


def assert_same_run(test, got, want):
    """Two runs' metrics.json equal, apart from the wall-clock fields and what the recorder lost
    (deploy/analyze's WALL_CLOCK_KEYS and RECORDING_KEYS)."""
    sys.path.insert(0, os.path.join(ROOT, "deploy", "analysis"))
    import analyze
    strip = lambda m: {k: v for k, v in m.items() if k not in analyze.WALL_CLOCK_KEYS + analyze.RECORDING_KEYS}  # noqa: E731
    test.assertEqual(json.dumps(strip(got), indent=1), json.dumps(strip(want), indent=1))


# Per-tick topics and the columns that are the wall clock, not the run (assert_sim_matches).
SIM_TOPICS = {"robot_state": (), "ground_truth": (), "estimator_state": (), "planner_reference": (),
              "joint_command": (), "controller_diagnostics": ("compute_time_us",)}
TRANSPORT_COLUMNS = ("log_time_ns", "publish_time_ns")


def samples_by_tick(test, recording, topic, ignore, tmp):
    """{tick: set of rows} of `topic` in `recording`, the transport's and the `ignore`d columns left out."""
    out = os.path.join(tmp, topic + ".csv")
    r = subprocess.run([os.path.join(BIN, "toehold-bag"), "export", recording, "--topic", "toehold/" + topic, "-o", out],
                       stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=240)
    test.assertEqual(r.returncode, 0, r.stdout)
    with open(out) as f:
        rows = list(csv.reader(f))
    header = rows[0]
    for c in ignore:
        test.assertIn(c, header, f"{topic}: no column {c}")
    keep = [i for i, c in enumerate(header) if c not in TRANSPORT_COLUMNS and c not in ignore]
    tick = header.index("header.tick")
    by_tick = {}
    for row in rows[1:]:
        by_tick.setdefault(int(row[tick]), set()).add(tuple(row[i] for i in keep))
    os.remove(out)
    return by_tick


def assert_sim_matches(test, scenario, dds, dds_run, args=()):
    """toehold-sim (one process, no DDS) on `scenario` with `args` gives the DDS stack's run (`dds`: its
    metrics, `dds_run`: its run dir): the same metrics.json apart from wall-clock fields, and the same
    samples, field for field, on every per-tick topic. Returns the sim's metrics."""
    sim, sim_run = run_sim(test, scenario, args=args)
    assert_same_run(test, sim, dds)
    with tempfile.TemporaryDirectory() as tmp:
        for topic, ignore in SIM_TOPICS.items():
            a = samples_by_tick(test, os.path.join(dds_run, "recording.mcap"), topic, ignore, tmp)
            b = samples_by_tick(test, os.path.join(sim_run, "recording.mcap"), topic, ignore, tmp)
            # The DDS stack re-sends a tick's sample to late joiners (the same
            # sample again) and its first samples can precede the recorder's
            # discovery: every tick both have must agree, and the sim has all.
            test.assertTrue(all(len(v) == 1 for v in a.values()), f"{topic}: a tick with two different samples")
            common = sorted(set(a) & set(b))
            test.assertGreater(len(common), 0.99 * len(b), f"{topic}: {len(common)} common ticks of {len(b)}")
            test.assertEqual(sorted(b), list(range(len(b))) if topic in ("robot_state", "ground_truth") else sorted(b))
            differ = [k for k in common if a[k] != b[k]]
            test.assertEqual(differ[:5], [], f"{topic}: {len(differ)} ticks differ, first {differ[:5]}")
            print(f"{scenario} {topic}: {len(common)} ticks field-for-field equal", flush=True)
    os.remove(os.path.join(sim_run, "recording.mcap"))
    return sim


# toehold-sim is one single-threaded process and deterministic: a test that
# runs several of them runs two at a time on the CI's two cores (the test
# holds the stack lock, so nothing timed shares them).
SIM_WORKERS = 2


def run_sims(test, runs, workers=SIM_WORKERS):
    """run_sim for each (scenario, sets, kwargs) in `runs`, `workers` at a time:
    a list of futures in the same order, each giving run_sim's (metrics, run
    dir) or raising what it raised (call .result() inside the case's subTest)."""
    pool = concurrent.futures.ThreadPoolExecutor(max_workers=workers)
    futures = [pool.submit(run_sim, test, scenario, sets, **kwargs) for scenario, sets, kwargs in runs]
    pool.shutdown(wait=False)
    return futures


def main(case_class, which):
    """Runs the one case named on the command line: which = {ArgName: method name}."""
    if len(sys.argv) != 2 or sys.argv[1] not in which:
        print(f"usage: {sys.argv[0]} {' | '.join(which)}", file=sys.stderr)
        sys.exit(2)
    suite = unittest.TestSuite([case_class(which[sys.argv[1]])])
    sys.exit(0 if unittest.TextTestRunner(verbosity=2).run(suite).wasSuccessful() else 1)
