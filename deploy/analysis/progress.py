#!/usr/bin/python3
"""deploy/run's terminal view of a launch: reads the launcher's output on
stdin and keeps one progress line (simulated time, walking state, steps,
realtime factor) from the planner's `progress` log lines; warnings, errors
and launcher messages are printed above it. The full log is in launch.log."""
import re
import sys
import time

PROGRESS = re.compile(r"\[planner\].*progress t = ([0-9.]+) s: (.*)$")
SHOW = re.compile(r"\[(error|critical)\]|^\[launch\]")


def main():
    tty = sys.stdout.isatty()
    start = time.monotonic()
    line = ""
    last_print = 0.0
    for raw in sys.stdin:
        raw = raw.rstrip("\n")
        m = PROGRESS.search(raw)
        if m:
            sim = float(m.group(1))
            wall = time.monotonic() - start
            line = f"t = {sim:6.2f} s | {m.group(2)} | {sim / wall if wall > 0 else 0:.2f}x realtime"
            if tty:
                sys.stdout.write("\r\033[K" + line)
                sys.stdout.flush()
            elif time.monotonic() - last_print > 2.0:
                print(line, flush=True)
                last_print = time.monotonic()
            continue
        if SHOW.search(raw) and "started" not in raw:
            if tty:
                sys.stdout.write("\r\033[K")
            print(raw, flush=True)
            if tty and line:
                sys.stdout.write(line)
                sys.stdout.flush()
    if line:
        if tty:
            sys.stdout.write("\r\033[K")
        print(line, flush=True)


if __name__ == "__main__":
    main()
