#!/usr/bin/python3
"""DDS runtime behaviour seen from outside a real service process:
bad configuration and bad domain ids give a clear message and exit code,
and SIGINT ends a service blocked on its waitset within 1 s."""
import os
import subprocess
import sys
import tempfile
import time
import unittest

BIN = os.environ["TOEHOLD_BIN_DIR"]
SERVICE = os.path.join(BIN, "toehold-estimator")


def run(env_extra, args=(), timeout=20):
    env = dict(os.environ)
    env.update(env_extra)
    return subprocess.run([SERVICE, *args], env=env, capture_output=True, text=True, timeout=timeout)


class RuntimeErrors(unittest.TestCase):
    def test_malformed_cyclone_config(self):
        with tempfile.NamedTemporaryFile("w", suffix=".xml", delete=False) as f:
            f.write("<CycloneDDS><Domain><General><Bogus>1</Bogus></General>")
        r = run({"CYCLONEDDS_URI": "file://" + f.name})
        os.unlink(f.name)
        self.assertEqual(r.returncode, 3, r.stderr)
        self.assertIn("DDS error", r.stderr)
        self.assertIn("dds_create_participant", r.stderr)
        self.assertIn(f.name, r.stderr)

    def test_domain_id_out_of_range_from_environment(self):
        r = run({"TOEHOLD_DOMAIN": "999"})
        self.assertEqual(r.returncode, 2, r.stderr)
        self.assertIn("expected 0..232, got 999", r.stderr)

    def test_domain_id_not_a_number(self):
        r = run({"TOEHOLD_DOMAIN": "seven"})
        self.assertEqual(r.returncode, 2, r.stderr)
        self.assertIn("got 'seven'", r.stderr)

    def test_domain_flag_out_of_range(self):
        r = run({}, ["--domain", "4000"])
        self.assertNotEqual(r.returncode, 0)
        self.assertIn("--domain", r.stderr + r.stdout)

    def test_multihost_peers_without_an_interface(self):
        r = run({"TOEHOLD_DDS_PEERS": "10.0.0.1,10.0.0.2", "TOEHOLD_DDS_INTERFACE": ""})
        self.assertEqual(r.returncode, 2, r.stderr)
        self.assertIn("TOEHOLD_DDS_INTERFACE: expected this host's address or interface name", r.stderr)

    def test_multihost_peer_that_is_not_an_address(self):
        r = run({"TOEHOLD_DDS_PEERS": '10.0.0.1,"/><Bogus', "TOEHOLD_DDS_INTERFACE": "10.0.0.1"})
        self.assertEqual(r.returncode, 2, r.stderr)
        self.assertIn("TOEHOLD_DDS_PEERS: expected comma-separated host addresses", r.stderr)
        self.assertIn("entry 2", r.stderr)

    def test_security_without_this_services_identity(self):
        with tempfile.TemporaryDirectory() as pki:
            r = run({"TOEHOLD_DDS_SECURITY": pki})
        self.assertEqual(r.returncode, 4, r.stderr)
        self.assertIn(f"DDS Security: expected identity 'estimator' at '{pki}/estimator.xml'", r.stderr)


class Shutdown(unittest.TestCase):
    def test_sigint_on_blocked_reader_returns_within_one_second(self):
        p = subprocess.Popen([SERVICE, "--heartbeat", "30"], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        try:
            # Wait until it is up and blocked on its waitset (no input arrives).
            line = p.stdout.readline()
            self.assertIn("on DDS domain", line)
            time.sleep(0.3)
            t0 = time.monotonic()
            p.send_signal(2)
            rc = p.wait(timeout=5)
            took = time.monotonic() - t0
        finally:
            if p.poll() is None:
                p.kill()
        self.assertEqual(rc, 0)
        self.assertLess(took, 1.0, f"shutdown took {took:.3f} s")


if __name__ == "__main__":
    unittest.main(verbosity=2)
