#!/usr/bin/env python3
"""Two or more evaluations of the same split side by side (markdown on stdout).

usage: compare_evals.py MODELS_INFO SPLIT_DIR EVAL_DIR...

Each EVAL_DIR is an `rdpn-train eval --out` folder (targets.csv, the BOP results csv). For every
object, per evaluation: ADD(-S) within 0.1 d, 5 deg 5 cm, median rotation and translation error,
and the depth error of the estimates against SPLIT_DIR's scene_gt.json (median |dz| and the mean
of dz / z, the relative depth bias; images with one instance of the object only). Each evaluation
after the first is compared with the first target by target at 0.1 d: the targets only the first
passes / only this one passes, and the exact two-sided sign test on them.

The offset column says how much of the view-dependent depth the estimates carry: with o the true
offset of an instance's origin behind its visible surface (t_z minus the median of the split's
depth image over its mask_visib, full resolution) and o' the same for the estimate's t_z, the
least-squares line o' = a o + b (a = 1, b = 0: the offset fully explained; a < 1: shrunk towards
the mean). Needs python3's cv2 (Debian's python3-opencv); without it the column says n/a (run it
with /usr/bin/python3 where another python3 comes first).
"""
import csv
import glob
import json
import os
import statistics
import sys

try:
    import cv2
except ImportError:  # the offset column needs it
    cv2 = None

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from ablation_table import sign_test  # noqa: E402


def targets(folder):
    """{obj_id: {(scene_id, im_id, gt_index): row}} of one evaluation's targets.csv."""
    out = {}
    with open(os.path.join(folder, "targets.csv")) as f:
        for r in csv.DictReader(f):
            out.setdefault(r["obj_id"], {})[(r["scene_id"], r["im_id"], r["gt_index"])] = r
    return out


def visible_median_depth(scene, cameras, im, gt_index):
    """The median depth (mm) of the split's depth image over one instance's visible mask;
    cameras: the scene's scene_camera.json."""
    depth = cv2.imread(os.path.join(scene, "depth", "%06d.png" % im), cv2.IMREAD_UNCHANGED)
    mask = cv2.imread(os.path.join(scene, "mask_visib", "%06d_%06d.png" % (im, gt_index)),
                      cv2.IMREAD_UNCHANGED)
    if depth is None or mask is None:
        return None
    values = sorted(depth[(mask > 0) & (depth > 0)].tolist())
    if not values:
        return None
    return values[(len(values) - 1) // 2] * cameras[str(im)].get("depth_scale", 1.0)


def offset_line(pairs):
    """Least-squares a, b of o' = a o + b over (o, o') pairs."""
    if len(pairs) < 2 or cv2 is None:
        return None
    mean_o = statistics.mean(o for o, _ in pairs)
    mean_e = statistics.mean(e for _, e in pairs)
    var = sum((o - mean_o) ** 2 for o, _ in pairs)
    if var == 0:
        return None
    a = sum((o - mean_o) * (e - mean_e) for o, e in pairs) / var
    return a, mean_e - a * mean_o


def depth_errors(folder, split, obj_id):
    """dz (mm), dz / z and (true, estimated) offsets behind the visible surface (mm) of the
    estimates of obj_id in images holding one instance of it."""
    results = glob.glob(os.path.join(folder, "*.csv"))
    results = [p for p in results if os.path.basename(p) != "targets.csv"]
    if len(results) != 1:
        sys.exit("%s: expected one BOP results csv, found %d" % (folder, len(results)))
    estimates = {}
    with open(results[0]) as f:
        for r in csv.DictReader(f):
            if r["obj_id"] == obj_id:
                estimates[(int(r["scene_id"]), int(r["im_id"]))] = float(r["t"].split()[2])
    dz, relative, offsets = [], [], []
    for scene in sorted(glob.glob(os.path.join(split, "[0-9]" * 6))):
        gt = json.load(open(os.path.join(scene, "scene_gt.json")))
        cameras = json.load(open(os.path.join(scene, "scene_camera.json"))) if cv2 else None
        for im, instances in gt.items():
            mine = [i for i, g in enumerate(instances) if str(g["obj_id"]) == obj_id]
            key = (int(os.path.basename(scene)), int(im))
            if len(mine) != 1 or key not in estimates:
                continue
            z = instances[mine[0]]["cam_t_m2c"][2]
            dz.append(estimates[key] - z)
            relative.append((estimates[key] - z) / z)
            surface = visible_median_depth(scene, cameras, int(im), mine[0]) if cv2 else None
            if surface is not None:
                offsets.append((z - surface, estimates[key] - surface))
    return dz, relative, offsets


def median(values):
    """The upper middle value, as the evaluator's report (train/eval/eval_report.cc)."""
    values = sorted(values)
    return values[len(values) // 2] if values else float("nan")


def main():
    if len(sys.argv) < 4:
        sys.exit(__doc__)
    info = json.load(open(sys.argv[1]))
    split, folders = sys.argv[2], sys.argv[3:]
    evals = [targets(f) for f in folders]
    objects = sorted(evals[0], key=int)
    if len(objects) > 1:  # every target pooled, each within its own object's 0.1 d
        for e in evals:
            e["all"] = {(o,) + k: r for o in objects for k, r in e.get(o, {}).items()}
        objects.append("all")
    print("| obj | evaluation | targets | ADD(-S) 0.1 d | 5 deg 5 cm | median re (deg) | "
          "median te (mm) | median abs dz (mm) | mean dz / z | offset o' = a o + b (mm) | "
          "only first / only this | p |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for obj_id in objects:
        first = evals[0][obj_id]
        was = {k: float(r["add_s_mm"]) < 0.1 * info[r["obj_id"]]["diameter"]
               for k, r in first.items()}
        for folder, found in zip(folders, evals):
            rows = found.get(obj_id, {})
            if rows.keys() != first.keys():
                sys.exit("%s and %s evaluated different targets" % (folders[0], folder))
            passed = {k: float(r["add_s_mm"]) < 0.1 * info[r["obj_id"]]["diameter"]
                      for k, r in rows.items()}
            five = sum(float(r["re_deg"]) < 5 and float(r["te_mm"]) < 50 for r in rows.values())
            dz, relative, offsets = [], [], []
            for o in (objects[:-1] if obj_id == "all" else [obj_id]):
                d, rel, off = depth_errors(folder, split, o)
                dz += d
                relative += rel
                offsets += off
            line = offset_line(offsets)
            offset = "%.2f o %+.1f" % line if line else "n/a"
            compare = "-", "-"
            if folder != folders[0]:
                only_first = sum(was[k] and not passed[k] for k in rows)
                only_this = sum(passed[k] and not was[k] for k in rows)
                compare = ("%d / %d" % (only_first, only_this),
                           "%.3g" % sign_test(only_first, only_this))
            print(("| %s | %s | %d | %.1f %% | %.1f %% | %.1f | %.1f | %.1f | %+.2f %% | %s "
                   "| %s | %s |") % (
                obj_id, folder.rstrip("/"), len(rows),
                100.0 * sum(passed.values()) / len(rows), 100.0 * five / len(rows),
                median(float(r["re_deg"]) for r in rows.values()),
                median(float(r["te_mm"]) for r in rows.values()), median(abs(d) for d in dz),
                100.0 * statistics.mean(relative) if relative else float("nan"), offset,
                *compare))


if __name__ == "__main__":
    main()
