#!/usr/bin/env python3
"""The ablation table of scripts/accuracy_lmo.sh (markdown on stdout).

usage: ablation_table.py OUT STEPS MODELS_INFO SETTING...

Reads, for each SETTING with a finished evaluation, OUT/eval/ablation<STEPS>_<SETTING>{,_fit_icp}/
(metrics.json, targets.csv), OUT/runs/ablation<STEPS>_<SETTING>/log.csv and OUT/times.txt. The
driller is obj 8; MODELS_INFO (BOP models_info.json) gives its diameter d. Besides the rates, each
row compares its fit + ICP poses with the 'residual' row's target by target at 0.1 d: how many
targets pass with this setting only and with residual only, and the exact two-sided sign test on
those discordant targets (the chance of a split at least this uneven if neither setting is better).
"""
import csv
import json
import math
import os
import re
import sys

OBJ = "8"
TERMS = ("mask", "region", "coord", "rot", "centroid", "z")


def driller_row(out, folder):
    rows = json.load(open(os.path.join(out, "eval", folder, "metrics.json")))["rows"]
    return [r for r in rows if r["name"] == OBJ][0]


def passes(out, folder, threshold_mm):
    """{(scene_id, im_id, gt_index): ADD(-S) < threshold} of the driller targets of one eval."""
    with open(os.path.join(out, "eval", folder, "targets.csv")) as f:
        return {(r["scene_id"], r["im_id"], r["gt_index"]): float(r["add_s_mm"]) < threshold_mm
                for r in csv.DictReader(f) if r["obj_id"] == OBJ}


def sign_test(a, b):
    """Exact two-sided sign test of a against b discordant pairs."""
    n = a + b
    if n == 0:
        return 1.0
    tail = sum(math.comb(n, i) for i in range(min(a, b) + 1)) / 2.0**n
    return min(1.0, 2 * tail)


def paired(out, name, reference, threshold_mm, rate):
    """rate: the evaluator's own fit + ICP rate at 0.1 d of `name` (metrics.json)."""
    if name == reference:
        return "-"
    mine = passes(out, name + "_fit_icp", threshold_mm)
    theirs = passes(out, reference + "_fit_icp", threshold_mm)
    if mine.keys() != theirs.keys():
        sys.exit("%s and %s evaluated different targets" % (name, reference))
    # Catches a pass rule here that drifted from the evaluator's.
    if abs(sum(mine.values()) / len(mine) - rate) > 1e-9:
        sys.exit("%s: targets.csv within 0.1 d disagrees with metrics.json (%.4f)" % (name, rate))
    only_mine = sum(mine[k] and not theirs[k] for k in mine)
    only_theirs = sum(theirs[k] and not mine[k] for k in mine)
    return "%d / %d, p %.3f" % (only_mine, only_theirs, sign_test(only_mine, only_theirs))


def training_seconds(out, name):
    """Sum over every invocation of a resumed run; '-' where none was logged."""
    pattern = re.compile(r"%s: training wall time (\d+) s" % re.escape(name))
    with open(os.path.join(out, "times.txt")) as f:
        times = [int(m.group(1)) for m in map(pattern.match, f) if m]
    return str(sum(times)) if times else "-"


def final_loss_terms(out, name):
    """Mean of the last ten logged steps of each loss term the run has."""
    with open(os.path.join(out, "runs", name, "log.csv")) as f:
        log = list(csv.DictReader(f))
    last = log[-10:]
    terms = [k for k in TERMS if log[0].get(k, "") != ""]
    return " ".join("%s %.3f" % (k, sum(float(r[k]) for r in last) / len(last)) for k in terms)


def main():
    if len(sys.argv) < 5:
        sys.exit(__doc__)
    out, steps, models_info = sys.argv[1:4]
    settings = sys.argv[4:]
    threshold_mm = 0.1 * json.load(open(models_info))[OBJ]["diameter"]
    reference = "ablation%s_residual" % steps
    pct = lambda v, s=100: "-" if v is None else "%.1f" % (s * v)
    print("Driller (obj 8), %s steps of 8 samples each, test_pbr (no VSD). 'residual' is the"
          % steps)
    print("default setting (residual coordinates, K_crop, both correspondences, 32 anchors); every")
    print("other row changes one switch of it. Loss terms: mean of the last ten logged steps.")
    print()
    print("Pose head, and (last columns) the pose fitted to the depth (--pose fit --icp); 'vs")
    print("residual': targets within 0.1 d with this setting's fit only / with residual's only,")
    print("exact two-sided sign test.")
    print()
    print("| setting | ADD(-S) 0.02d | 0.05d | 0.1d | AUC ADD-S | median re (deg) | median te (mm) "
          "| fit+ICP 0.02d | 0.05d | 0.1d | vs residual | training s | final loss terms |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for setting in settings:
        name = "ablation%s_%s" % (steps, setting)
        if not os.path.exists(os.path.join(out, "eval", name + "_fit_icp", "targets.csv")):
            print("%s: not evaluated yet, left out" % name, file=sys.stderr)
            continue
        head, fit = driller_row(out, name), driller_row(out, name + "_fit_icp")
        cells = [setting] + [pct(head[k]) for k in ("add_s_0.02d", "add_s_0.05d", "add_s_0.1d",
                                                    "auc_adds")]
        cells += [pct(head["median_re_deg"], 1), pct(head["median_te_mm"], 1)]
        cells += [pct(fit[k]) for k in ("add_s_0.02d", "add_s_0.05d", "add_s_0.1d")]
        cells += [paired(out, name, reference, threshold_mm, fit["add_s_0.1d"]),
                  training_seconds(out, name),
                  final_loss_terms(out, name)]
        print("| " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
