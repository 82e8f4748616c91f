#!/usr/bin/env python3
"""Accuracy against training minutes of one LM-O run (markdown on stdout).

usage: accuracy_curve.py OUT RUN OBJ_ID [POSE ...]

For each kept checkpoint OUT/runs/RUN/checkpoint-STEP.pt (train.keep_every) whose evaluations
OUT/eval/RUN_curve<STEP>_<POSE>/metrics.json exist (scripts/accuracy_lmo.sh curve writes them), one
row: the step, the training wall minutes at that step (log.csv's wall_s), and per POSE (default
head; the folder suffix: head, lsf, fit, head_icp, fit_icp) ADD(-S) 0.1 d, 5 deg 5 cm and the
median rotation / translation errors of object OBJ_ID.
"""
import csv
import json
import os
import re
import sys


def wall_minutes(log_csv):
    """{step: wall minutes} of a run's log.csv."""
    with open(log_csv) as f:
        return {int(r["step"]): float(r["wall_s"]) / 60 for r in csv.DictReader(f) if r.get("wall_s")}


def object_row(metrics_json, obj_id):
    rows = json.load(open(metrics_json))["rows"]
    found = [r for r in rows if str(r["obj_id"]) == obj_id]
    return found[0] if found else None


def main(argv):
    if len(argv) < 4:
        sys.exit(__doc__)
    out, run, obj_id = argv[1:4]
    poses = argv[4:] or ["head"]
    run_dir = os.path.join(out, "runs", run)
    minutes = wall_minutes(os.path.join(run_dir, "log.csv"))
    steps = sorted(int(m.group(1)) for m in
                   (re.match(r"checkpoint-(\d+)\.pt$", n) for n in os.listdir(run_dir)) if m)
    header = "| step | training minutes |" + "".join(
        " %s: ADD(-S) 0.1 d | 5 deg 5 cm | median re | median te |" % p for p in poses)
    print(header)
    print("|" + "---|" * (2 + 4 * len(poses)))
    for step in steps:
        cells = []
        for pose in poses:
            path = os.path.join(out, "eval", "%s_curve%d_%s" % (run, step, pose), "metrics.json")
            row = object_row(path, obj_id) if os.path.exists(path) else None
            if row is None:
                cells.append(" - | - | - | - |")
                continue
            cells.append(" %.1f %% | %.1f %% | %.1f deg | %.1f mm |" % (
                100 * row["add_s_0.1d"], 100 * row["5deg_5cm"], row["median_re_deg"],
                row["median_te_mm"]))
        if all(c == " - | - | - | - |" for c in cells):
            continue
        print("| %d | %.1f |%s" % (step, minutes.get(step, float("nan")), "".join(cells)))

if __name__ == "__main__":
    main(sys.argv)
