#!/usr/bin/python3
"""What each service binary links (readelf -d, its NEEDED entries): the robot
seam's promise that a real-robot bridge builds without any physics engine.

    link_check.py READELF BIN_DIR

toehold-bridge-mock, toehold-estimator, toehold-planner and
toehold-controller need no libode; toehold-plant and toehold-sim do (so an
unreadable or empty NEEDED list cannot pass the check).
"""
import os
import subprocess
import sys
import unittest

READELF, BIN = sys.argv[1], sys.argv[2]


def needed(exe):
    out = subprocess.run([READELF, "-d", os.path.join(BIN, exe)], check=True, capture_output=True, text=True).stdout
    return [line.split("[", 1)[1].rstrip("]") for line in out.splitlines() if "(NEEDED)" in line]


class LinkCheck(unittest.TestCase):
    def test_only_the_simulation_links_ode(self):
        for exe in ("toehold-plant", "toehold-sim"):
            libs = needed(exe)
            self.assertTrue(any(lib.startswith("libode") for lib in libs), f"{exe}: expected libode, got {libs}")
        for exe in ("toehold-bridge-mock", "toehold-estimator", "toehold-planner", "toehold-controller"):
            libs = needed(exe)
            self.assertTrue(any(lib.startswith("libddsc") for lib in libs), f"{exe}: expected libddsc, got {libs}")
            self.assertFalse(any(lib.startswith("libode") for lib in libs), f"{exe}: expected no libode, got {libs}")


if __name__ == "__main__":
    unittest.main(argv=sys.argv[:1])
