#!/usr/bin/python3
"""Two hosts (issue 13 item 6): two network namespaces that this test creates,
joined by a veth pair (10.213.<domain>.1 and .2), and removes again. The plant
and the recorder run in one (`deploy/launch` with sim.yaml's services of that
host), the estimator, planner, operator and controller in the other, each
side's services configured by deploy/cyclonedds/multihost.xml with
TOEHOLD_DDS_INTERFACE (its own address) and TOEHOLD_DDS_PEERS (both). The
`stand` scenario in lockstep, plain and with DDS Security (--secure's PKI,
deploy/secure/make-pki, the same files on both hosts), gives the run
toehold-sim gives on one host, metric for metric.

Where `ip netns` is not permitted (no CAP_SYS_ADMIN, e.g. an unprivileged
container) the test prints why and exits 77: CTest reports it skipped.

    test_multihost.py Stand | StandSecure
"""
import json
import os
import signal
import subprocess
import sys
import tempfile
import unittest

import yaml

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import testkit  # noqa: E402

ROOT = testkit.ROOT

SCENARIO = "stand"
SKIP = 77  # CTest's SKIP_RETURN_CODE for these tests
DOMAIN = int(os.environ.get("TOEHOLD_DOMAIN", "0"))
HOSTS = {"robot": ("recorder", "plant"), "control": ("estimator", "planner", "operator", "controller")}


def ip(*args, check=True):
    return subprocess.run(["ip", *args], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, check=check,
                          timeout=30)


class MultiHost(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.mkdtemp(prefix="toehold-multihost-")
        self.ns = {h: f"toehold-{DOMAIN}-{h}" for h in HOSTS}
        self.addr = {"robot": f"10.213.{DOMAIN}.1", "control": f"10.213.{DOMAIN}.2"}
        veth = {"robot": f"th{DOMAIN}r", "control": f"th{DOMAIN}c"}
        for h in HOSTS:
            ip("netns", "del", self.ns[h], check=False)  # a run killed before its cleanup
            ip("netns", "add", self.ns[h])
            self.addCleanup(ip, "netns", "del", self.ns[h], check=False)  # takes its veth end along
        ip("link", "add", veth["robot"], "type", "veth", "peer", "name", veth["control"])
        for h in HOSTS:
            ip("link", "set", veth[h], "netns", self.ns[h])
            ip("-n", self.ns[h], "addr", "add", self.addr[h] + "/24", "dev", veth[h])
            ip("-n", self.ns[h], "link", "set", veth[h], "up")
            ip("-n", self.ns[h], "link", "set", "lo", "up")
        with open(os.path.join(ROOT, "deploy", "stacks", "sim.yaml")) as f:
            stack = yaml.safe_load(f)
        self.stacks = {}
        for h, names in HOSTS.items():
            part = dict(stack, services=[s for s in stack["services"] if s["name"] in names])
            self.assertEqual(len(part["services"]), len(names))
            self.stacks[h] = os.path.join(self.dir, f"{h}.yaml")
            with open(self.stacks[h], "w") as f:
                yaml.safe_dump(part, f)

    def launch(self, host, recording, secure_dir):
        env = {"TOEHOLD_DOMAIN": str(DOMAIN), "TOEHOLD_DDS_INTERFACE": self.addr[host],
               "TOEHOLD_DDS_PEERS": ",".join(self.addr.values())}
        if secure_dir:
            env["TOEHOLD_DDS_SECURITY"] = secure_dir
        out = open(os.path.join(self.dir, f"{host}.out"), "w")
        p = subprocess.Popen(["ip", "netns", "exec", self.ns[host], "env", *[f"{k}={v}" for k, v in env.items()],
                              os.path.join(ROOT, "deploy", "launch"), self.stacks[host], "--bin-dir", testkit.BIN,
                              "--log", os.path.join(self.dir, f"{host}.log"), "--set", f"scenario={SCENARIO}",
                              "--set", "mode=", "--set", f"recording={recording}"],
                             stdout=out, stderr=subprocess.STDOUT)
        self.addCleanup(lambda: p.poll() is not None or (p.send_signal(signal.SIGINT), p.wait(timeout=60)))
        return p

    def output(self, host):
        with open(os.path.join(self.dir, f"{host}.out"), encoding="latin-1") as f:
            return f.read()

    def check(self, secure):
        pki = None
        if secure:
            pki = os.path.join(self.dir, "pki")
            r = subprocess.run([os.path.join(ROOT, "deploy", "secure", "make-pki"), pki], stdout=subprocess.PIPE,
                               stderr=subprocess.STDOUT, text=True, timeout=120)
            self.assertEqual(r.returncode, 0, r.stdout)
        recording = os.path.join(self.dir, "recording.mcap")
        control = self.launch("control", recording, pki)
        robot = self.launch("robot", recording, pki)
        try:
            rc = robot.wait(timeout=180)
        except subprocess.TimeoutExpired:
            self.fail(f"the robot host's stack did not end: {self.output('robot')[-3000:]}\n"
                      f"control host: {self.output('control')[-3000:]}")
        self.assertEqual(rc, 0, self.output("robot")[-4000:])
        control.send_signal(signal.SIGINT)
        self.assertEqual(control.wait(timeout=60), 0, self.output("control")[-4000:])
        if secure:
            for h, names in HOSTS.items():
                for n in names:
                    self.assertIn(f"DDS Security as '{n}'", self.output(h))
        m = testkit.analyze_run(self, self.dir, SCENARIO)
        print(f"two hosts{' (secure)' if secure else ''}: {json.dumps(m)}", flush=True)
        one, _ = testkit.run_sim(self, SCENARIO, keep_recording=False)
        self.assertFalse(m["fell"], m)
        self.assertEqual(m["ticks"], 5001, m)
        testkit.assert_same_run(self, m, one)

    def test_stand(self):
        self.check(secure=False)

    def test_stand_secure(self):
        self.check(secure=True)


def netns_permitted():
    probe = f"toehold-{DOMAIN}-probe"
    r = ip("netns", "add", probe, check=False)
    if r.returncode != 0:
        return r.stdout.strip() or f"ip netns add exited {r.returncode}"
    ip("netns", "del", probe, check=False)
    return None


if __name__ == "__main__":
    why = netns_permitted()
    if why:
        print(f"SKIP: network namespaces are not permitted here ({why}): the two-host test needs ip netns")
        sys.exit(SKIP)
    testkit.main(MultiHost, {"Stand": "test_stand", "StandSecure": "test_stand_secure"})
