#!/usr/bin/python3
"""Every C++ file git tracks is formatted as the root .clang-format says.

    format_check.py CLANG_FORMAT    (run in the source tree)

Lists the files that are not, with the fix: clang-format -i FILE...
"""
import subprocess
import sys


def main():
    clang_format = sys.argv[1]
    files = subprocess.run(["git", "ls-files", "*.cpp", "*.hpp", "*.h"], check=True, stdout=subprocess.PIPE,
                           text=True).stdout.split()
    if not files:
        print("format_check: git lists no C++ file (not a git checkout?)", file=sys.stderr)
        return 1
    bad = []
    for f in files:
        r = subprocess.run([clang_format, "--dry-run", "--Werror", f], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                           text=True)
        if r.returncode != 0:
            bad.append(f)
    if bad:
        print(f"format_check: {len(bad)} of {len(files)} files are not formatted as .clang-format says; fix with:\n"
              f"  clang-format -i {' '.join(bad)}", file=sys.stderr)
        return 1
    print(f"format_check: {len(files)} files formatted")
    return 0


if __name__ == "__main__":
    sys.exit(main())
