"""What the Python integration tests share: running a scenario on
toehold-sim with deploy/analyze, and picking one test case from the command
line (CTest runs each case as its own test)."""
import concurrent.futures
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
    """Two runs' metrics.json equal, apart from the wall-clock fields (deploy/analyze's WALL_CLOCK_KEYS)."""
    sys.path.insert(0, os.path.join(ROOT, "deploy", "analysis"))
    import analyze
    strip = lambda m: {k: v for k, v in m.items() if k not in analyze.WALL_CLOCK_KEYS}  # noqa: E731
    test.assertEqual(json.dumps(strip(got), indent=1), json.dumps(strip(want), indent=1))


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
