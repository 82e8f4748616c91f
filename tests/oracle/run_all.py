#!/usr/bin/env python3
"""Runs every oracle check (tests/oracle/README.md) and prints a table: check, result, seconds.

  /usr/bin/python3 tests/oracle/run_all.py --render BUILD/render/rdpn-render \
      [--train BUILD/train/rdpn-train] [--source .] [--shared ../shared] [--work DIR] [--verbose]

Exit code 0 when every check passes or skips, 1 when any fails. CTest runs the same scripts
one by one (oracle.* tests, label "oracle").
"""
import argparse
import os
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
CHECKS = [
    ("loaders", ["check_loaders.py"]),
    ("gt_info_bop_toolkit", ["check_gt_info.py", "--convention", "bop-toolkit"]),
    ("gt_info_opencv", ["check_gt_info.py", "--convention", "opencv"]),
    ("visib", ["check_visib.py"]),
    ("pose_errors", ["check_pose_errors.py"]),
    ("results_csv", ["check_results_csv.py"]),
]


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--render", required=True)
    p.add_argument("--train", default="")
    p.add_argument("--source", default=os.path.dirname(os.path.dirname(HERE)))
    p.add_argument("--shared", default="")
    p.add_argument("--work", default="")
    p.add_argument("--only", nargs="*", default=[], help="names of the checks to run")
    p.add_argument("--verbose", action="store_true", help="print every check's output")
    a = p.parse_args()
    shared = a.shared or os.path.join(a.source, "..", "shared")
    common = ["--render", a.render, "--source", a.source, "--shared", shared]
    if a.train:
        common += ["--train", a.train]
    if a.work:
        common += ["--work", a.work]
    env = dict(os.environ, EGL_PLATFORM=os.environ.get("EGL_PLATFORM", "surfaceless"),
               PYTHONDONTWRITEBYTECODE="1")
    rows, failed = [], False
    for name, cmd in CHECKS:
        if a.only and name not in a.only:
            continue
        started = time.time()
        r = subprocess.run([sys.executable, os.path.join(HERE, cmd[0])] + cmd[1:] + common,
                           stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env)
        seconds = time.time() - started
        result = {0: "pass", 77: "skip"}.get(r.returncode, "FAIL (%d)" % r.returncode)
        failed |= result.startswith("FAIL")
        rows.append((name, result, seconds))
        if a.verbose or result != "pass":
            print("==== oracle.%s: %s\n%s" % (name, result, r.stdout.rstrip()))
    print("\n| check | result | seconds |\n|---|---|---|")
    for name, result, seconds in rows:
        print("| oracle.%s | %s | %.1f |" % (name, result, seconds))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
