#!/usr/bin/python3
"""Prints the end of each failed test's output from CTest's logs
(LastTestsFailed.log names them, LastTest.log holds their output), so that
the reason for a failure is at the end of a long parallel run's output.

    ctest_failures.py BUILD/Testing/Temporary [--lines N]
"""
import argparse
import os
import re
import sys


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("temporary", help="CTest's Testing/Temporary directory")
    ap.add_argument("--lines", type=int, default=60, help="lines of each failed test's output (default 60)")
    a = ap.parse_args()
    failed_log = os.path.join(a.temporary, "LastTestsFailed.log")
    if not os.path.exists(failed_log):
        print(f"ctest_failures: no {failed_log}: no test failed, or CTest did not run", file=sys.stderr)
        return 0
    with open(failed_log, encoding="utf-8", errors="replace") as f:
        failed = [line.strip().split(":", 1)[1] for line in f if ":" in line]
    with open(os.path.join(a.temporary, "LastTest.log"), encoding="utf-8", errors="replace") as f:
        log = f.read()
    for name in failed:
        m = re.search(r"^\d+/\d+ Test: " + re.escape(name) + r"\n(.*?)^<end of output>", log, re.M | re.S)
        print(f"\n===== failed: {name} (its last {a.lines} lines of output) =====")
        if not m:
            print("(its output is not in LastTest.log)")
            continue
        print("\n".join(m.group(1).splitlines()[-a.lines:]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
