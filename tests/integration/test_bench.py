#!/usr/bin/python3
"""deploy/bench --quick: every benchmark runs and bench/results.json has
every key of every group, each figure a finite number (budgets are read from
the output, never asserted here: this machine is shared and noisy), and the
table names the command behind each figure. Not a timing: no running
service allocates on the heap per tick outside Cyclone DDS (heaptrack).

    test_bench.py Quick
"""
import importlib.machinery
import importlib.util
import json
import math
import os
import subprocess
import sys
import tempfile
import unittest

ROOT = os.environ["TOEHOLD_SOURCE_DIR"]
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import testkit  # noqa: E402


def load_bench():
    path = os.path.join(ROOT, "deploy", "bench")
    spec = importlib.util.spec_from_loader("bench", importlib.machinery.SourceFileLoader("bench", path))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def numbers(value):
    if isinstance(value, dict):
        for v in value.values():
            yield from numbers(v)
    elif isinstance(value, (int, float)) and not isinstance(value, bool):
        yield value


class Bench(unittest.TestCase):
    def test_quick(self):
        bench = load_bench()
        with tempfile.TemporaryDirectory() as tmp:
            out = os.path.join(tmp, "results.json")
            r = subprocess.run([os.path.join(ROOT, "deploy", "bench"), "--quick", "--no-build", "--out", out],
                               stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=600)
            self.assertEqual(r.returncode, 0, r.stdout[-4000:])
            with open(out) as f:
                results = json.load(f)
            with open(os.path.join(tmp, "results.md")) as f:
                table = f.read()
        print(r.stdout[-3000:], flush=True)
        for group, keys in bench.KEYS.items():
            self.assertIn(group, results)
            for k in keys:
                self.assertIn(k, results[group], f"{group}.{k}")
                if k == "command":
                    self.assertIsInstance(results[group][k], str)
                    self.assertTrue(results[group][k])
            for x in numbers(results[group]):
                self.assertTrue(math.isfinite(x), f"{group}: {x}")
        self.assertGreater(len(results["model"]["benchmarks_ns"]), 5)
        # Every run stepped what it was asked for: 2 s of lockstep, 3 s on the wall clock.
        self.assertGreater(results["lockstep"]["realtime_factor"], 0)
        self.assertGreater(results["pipeline"]["realtime_factor"], 0)
        self.assertGreaterEqual(results["realtime_plant"]["ticks_stepped"], 2900)
        self.assertGreaterEqual(results["realtime_mock"]["ticks_stepped"], 2900)
        self.assertGreater(results["dds"]["round_trip_us"], 0)
        self.assertGreaterEqual(results["platform"]["wakeups"], 2900, "cyclictest: a thread per CPU, 3 s at 1 kHz")
        # No service loop allocates per tick outside Cyclone (its serdata: one per sample received, two per
        # sample written); one allocation a tick of ours would read 1.0 here.
        for service, n in results["allocations"]["outside_cyclone_per_tick"].items():
            self.assertLess(n, 0.1, f"{service}: {n} heap allocations per tick outside libddsc")
        for service, n in results["allocations"]["per_tick"].items():
            self.assertGreater(n, 0, f"{service}: heaptrack saw no allocation at all (Cyclone allocates per sample)")
        for row in table.splitlines()[2:]:
            self.assertRegex(row, r"^\| .+ \| .+ \| `.+` \|$")


if __name__ == "__main__":
    testkit.main(Bench, {"Quick": "test_quick"})
