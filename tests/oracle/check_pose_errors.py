#!/usr/bin/env python3
"""Check 4: the toolkit's pose errors and BOP19 scoring reproduce `rdpn-train eval`.

`rdpn-train eval --baseline` (no network needed: the box centre at the median depth, the mean
training rotation) runs on a small clean-depth split; its BOP results CSV is read with
inout.load_bop_results. For every target of targets.csv the toolkit's pose_error.add, adi, re,
te, mssd, mspd (symmetries by misc.get_symmetry_transformations, max_sym_disc_step 0.01, the
points of inout.load_ply) must give add_mm, adds_mm, re_deg, te_mm, mssd_mm, mspd_px to 1e-6
(relative, absolute below 1); pose_error.vsd (delta 15 mm, taus 0.05..0.5 d, step cost; the
toolkit's vispy renderer given cx + 0.5, cy + 0.5, the project's pixel-centre convention) the
mean of vsd_mean within a measured tolerance. The targets must be the toolkit's
(inout.get_im_targets with visib_gt_min 0.1). Then the errors go through eval_calc_errors.py's
per-image records (errors to every GT of the object, its sphere shortcuts), eval_calc_scores.py's
validity rule (visib_gt_min -1: the inst_count most visible), pose_matching.match_poses_scene and
score.calc_localization_scores for every threshold of eval_bop19_pose.py; the mean recalls must
give AR_MSSD, AR_MSPD, AR_VSD of metrics.json (pooled row "all", per object, mean of objects)
to the digits metrics.md prints (0.1 %).
"""
import csv
import glob
import math
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import oracle_common as oc  # noqa: E402

REL = 1e-6
# |vsd_mean(project) - vsd_mean(toolkit)| per target: the renderers differ on silhouette pixels
# (check 2b: 0-1 px per silhouette); measured (README), with a margin.
VSD_MEAN_TOL = 0.002
# AR_MSSD, AR_MSPD: the errors agree to 1e-8, so the same targets pass every threshold: exact.
# AR_VSD (renderers differ by a pixel on silhouettes): to the digits metrics.md prints (0.1 %).
AR_EXACT = 1e-9
AR_TOL = 0.0005


class ShiftedRenderer:
    """The toolkit's renderer with the principal point moved by half a pixel (OpenCV centres)."""

    def __init__(self, ren):
        self.ren = ren

    def render_object(self, obj_id, R, t, fx, fy, cx, cy):
        return self.ren.render_object(obj_id, R, t, fx, fy, cx + 0.5, cy + 0.5)


def close(a, b, rel=REL):
    if math.isinf(a) or math.isinf(b):
        return a == b
    return abs(a - b) <= rel * max(1.0, abs(b))


def run_eval(args, data, split, out, extra=()):
    oc.run([args.train, "eval", "--baseline", split, "--dataset", data, "--split",
            os.path.basename(split), "--out", out, "--quiet", "--overlays", "0"] + list(extra),
           "rdpn-train eval --baseline")
    csvs = [p for p in glob.glob(os.path.join(out, "*.csv")) if not p.endswith("targets.csv")]
    if len(csvs) != 1:
        print("FAIL: %s: expected one BOP results CSV besides targets.csv, found %s" % (out, csvs))
        sys.exit(oc.FAIL)
    return csvs[0]


def main():
    started = time.time()
    args = oc.parse_args(__doc__, need_train=True)
    oc.import_toolkit(args.shared, renderer=True)
    import numpy as np
    from bop_toolkit_lib import inout, misc, pose_error, pose_matching, score

    fails = oc.Failures()
    with oc.TempDir(args, "pose_errors") as root:
        data, split = oc.make_split(args, root, split="test_pbr", scenes=3, views=3, seed=21)
        out = os.path.join(root, "eval")
        results_csv = run_eval(args, data, split, out)
        ests = inout.load_bop_results(results_csv, version="bop19")
        with open(os.path.join(out, "targets.csv")) as f:
            targets = list(csv.DictReader(f))
        metrics = oc.load_json(os.path.join(out, "metrics.json"))
        models_dir = os.path.join(data, "models")
        models_info = inout.load_json(os.path.join(models_dir, "models_info.json"), keys_to_int=True)
        models = {o: inout.load_ply(p) for o, p in oc.model_paths(models_dir).items()}
        syms = {o: misc.get_symmetry_transformations(models_info[o], 0.01) for o in models_info}
        cam = oc.load_json(os.path.join(data, "camera.json"))
        W, H = int(cam["width"]), int(cam["height"])
        ren = ShiftedRenderer(oc.toolkit_renderer(W, H, oc.model_paths(models_dir)))
        taus = list(np.arange(0.05, 0.51, 0.05))

        ests_org = {}
        for e in ests:
            ests_org.setdefault((e["scene_id"], e["im_id"], e["obj_id"]), []).append(e)
        target_rows = {(int(t["scene_id"]), int(t["im_id"]), int(t["gt_index"])): t for t in targets}

        scenes = {}
        for sdir in oc.scene_dirs(split):
            sid = int(os.path.basename(sdir))
            scenes[sid] = {
                "gt": inout.load_scene_gt(os.path.join(sdir, "scene_gt.json")),
                "cam": inout.load_scene_camera(os.path.join(sdir, "scene_camera.json")),
                "info": inout.load_json(os.path.join(sdir, "scene_gt_info.json"), keys_to_int=True),
                "dir": sdir}

        # The toolkit's targets (visib_fract >= 0.1) against the rows of targets.csv.
        tk_targets = set()
        for sid, s in scenes.items():
            for im_id in s["gt"]:
                im_t = inout.get_im_targets(s["gt"][im_id], s["info"][im_id], 0.1)
                for gt_id, gt in enumerate(s["gt"][im_id]):
                    if gt["obj_id"] in im_t and s["info"][im_id][gt_id]["visib_fract"] >= 0.1:
                        tk_targets.add((sid, im_id, gt_id))
        fails.check(tk_targets == set(target_rows), "targets.csv", "targets (scene, im, gt)",
                    "%d of inout.get_im_targets(visib 0.1)" % len(tk_targets),
                    "%d rows, symmetric difference %s" % (
                        len(target_rows), sorted(tk_targets ^ set(target_rows))[:5]))

        worst = {k: 0.0 for k in ["add", "adi", "re", "te", "mssd", "mspd", "vsd_mean"]}
        per_target_vsd = {}
        errs_by_type = {"mssd": {}, "mspd": {}, "vsd": {}}  # scene -> list of error records
        for (sid, im_id, gt_id), row in sorted(target_rows.items()):
            s = scenes[sid]
            gt = s["gt"][im_id][gt_id]
            obj = gt["obj_id"]
            K = s["cam"][im_id]["cam_K"]
            key = (sid, im_id, obj)
            where = "targets.csv scene %d im %d gt %d (obj %d)" % (sid, im_id, gt_id, obj)
            if row["found"] != "1" or key not in ests_org:
                fails.check(row["found"] != "1" and key not in ests_org, where, "found",
                            "an estimate in %s" % os.path.basename(results_csv), row["found"])
                continue
            est = sorted(ests_org[key], key=lambda e: e["score"], reverse=True)[0]
            Re, te_, Rg, tg = est["R"], est["t"], gt["cam_R_m2c"], gt["cam_t_m2c"]
            pts = models[obj]["pts"]
            tk = {"add": pose_error.add(Re, te_, Rg, tg, pts),
                  "adi": pose_error.adi(Re, te_, Rg, tg, pts),
                  "re": pose_error.re(Re, Rg),
                  "te": float(pose_error.te(te_, tg)),
                  "mssd": pose_error.mssd(Re, te_, Rg, tg, pts, syms[obj]),
                  "mspd": pose_error.mspd(Re, te_, Rg, tg, K, pts, syms[obj])}
            mine = {"add": row["add_mm"], "adi": row["adds_mm"], "re": row["re_deg"],
                    "te": row["te_mm"], "mssd": row["mssd_mm"], "mspd": row["mspd_px"]}
            for k, v in mine.items():
                v = float(v)
                worst[k] = max(worst[k], abs(v - tk[k]) / max(1.0, abs(tk[k])))
                fails.check(close(v, tk[k]), where, k, "%.9g (pose_error.%s)" % (tk[k], k), v)
            depth = inout.load_depth(os.path.join(s["dir"], "depth", "%06d.png" % im_id))
            depth *= s["cam"][im_id]["depth_scale"]
            diameter = models_info[obj]["diameter"]
            vsd = pose_error.vsd(Re, te_, Rg, tg, depth, K, 15, taus, True, diameter, ren, obj,
                                 "step")
            per_target_vsd[(sid, im_id, gt_id)] = vsd
            vm = float(np.mean(vsd))
            if row["vsd_mean"] not in ("", "nan"):
                d = abs(float(row["vsd_mean"]) - vm)
                worst["vsd_mean"] = max(worst["vsd_mean"], d)
                fails.check(d <= VSD_MEAN_TOL, where, "vsd_mean",
                            "%.6f (pose_error.vsd) +- %g" % (vm, VSD_MEAN_TOL), row["vsd_mean"])

        # eval_calc_errors.py records (every estimate against every GT of its object), with the
        # toolkit's sphere shortcuts.
        for (sid, im_id, obj), obj_ests in ests_org.items():
            s = scenes[sid]
            K = s["cam"][im_id]["cam_K"]
            im_t = inout.get_im_targets(s["gt"][im_id], s["info"][im_id], 0.1)
            if obj not in im_t:
                continue
            ranked = sorted(enumerate(obj_ests), key=lambda x: x[1]["score"], reverse=True)
            ranked = ranked[: im_t[obj]["inst_count"]]
            for est_id, est in ranked:
                rec = {t: {"im_id": im_id, "obj_id": obj, "est_id": est_id, "score": est["score"],
                           "scene_id": sid, "errors": {}, "gt_visib_fracts": {}} for t in errs_by_type}
                for gt_id, gt in enumerate(s["gt"][im_id]):
                    if gt["obj_id"] != obj:
                        continue
                    Re, te_, Rg, tg = est["R"], est["t"], gt["cam_R_m2c"], gt["cam_t_m2c"]
                    d = models_info[obj]["diameter"]
                    overlap = np.linalg.norm(te_ - tg) < d
                    e_mssd = pose_error.mssd(Re, te_, Rg, tg, models[obj]["pts"], syms[obj]) \
                        if overlap else float("inf")
                    e_mspd = pose_error.mspd(Re, te_, Rg, tg, K, models[obj]["pts"], syms[obj])
                    if not misc.overlapping_sphere_projections(0.5 * d, te_.squeeze(), tg.squeeze()):
                        e_vsd = [1.0] * len(taus)
                    elif (sid, im_id, gt_id) in per_target_vsd:
                        e_vsd = per_target_vsd[(sid, im_id, gt_id)]
                    else:
                        depth = inout.load_depth(os.path.join(s["dir"], "depth", "%06d.png" % im_id))
                        depth *= s["cam"][im_id]["depth_scale"]
                        e_vsd = pose_error.vsd(Re, te_, Rg, tg, depth, K, 15, taus, True, d, ren,
                                               obj, "step")
                    vf = s["info"][im_id][gt_id]["visib_fract"]
                    # eval_calc_scores.py normalisations: MSSD by the diameter, MSPD by 640 / W.
                    rec["mssd"]["errors"][gt_id] = [e_mssd / d]
                    rec["mspd"]["errors"][gt_id] = [e_mspd * 640.0 / W]
                    rec["vsd"]["errors"][gt_id] = e_vsd
                    for t in rec:
                        rec[t]["gt_visib_fracts"][gt_id] = vf
                for t in rec:
                    errs_by_type[t].setdefault(sid, []).append(rec[t])

        def scores_for(err_type, th, tau_index=None):
            matches = []
            for sid, s in scenes.items():
                gt_valid = {}
                gt_curr = {}
                info_curr = {}
                for im_id in s["gt"]:
                    im_t = inout.get_im_targets(s["gt"][im_id], s["info"][im_id], 0.1)
                    if not im_t:
                        continue
                    gt_curr[im_id] = s["gt"][im_id]
                    info_curr[im_id] = s["info"][im_id]
                    # visib_gt_min = -1: the inst_count most visible GT poses are valid.
                    order = sorted(range(len(s["gt"][im_id])),
                                   key=lambda g: s["info"][im_id][g]["visib_fract"], reverse=True)
                    to_add = {o: t["inst_count"] for o, t in im_t.items()}
                    valid = [False] * len(s["gt"][im_id])
                    for g in order:
                        o = s["gt"][im_id][g]["obj_id"]
                        if to_add.get(o, 0) > 0:
                            valid[g] = True
                            to_add[o] -= 1
                    gt_valid[im_id] = valid
                recs = errs_by_type[err_type].get(sid, [])
                if tau_index is not None:
                    recs = [dict(r, errors={g: [e[tau_index]] for g, e in r["errors"].items()})
                            for r in recs]
                matches += pose_matching.match_poses_scene(sid, gt_curr, info_curr, gt_valid, recs,
                                                           [th], -1)
            return score.calc_localization_scores(sorted(scenes), sorted(models_info), matches, -1,
                                                  do_print=False)

        ths = {"mssd": list(np.arange(0.05, 0.51, 0.05)), "mspd": list(np.arange(5, 51, 5)),
               "vsd": list(np.arange(0.05, 0.51, 0.05))}
        ar = {}
        for err_type in ["mssd", "mspd", "vsd"]:
            runs = []
            if err_type == "vsd":
                for ti in range(len(taus)):
                    runs += [scores_for("vsd", th, ti) for th in ths["vsd"]]
            else:
                runs = [scores_for(err_type, th) for th in ths[err_type]]
            pooled = float(np.mean([r["recall"] for r in runs]))
            per_obj = {o: float(np.mean([r["obj_recalls"][o] for r in runs])) for o in models_info}
            with_targets = sorted({scenes[k[0]]["gt"][k[1]][k[2]]["obj_id"] for k in target_rows})
            ar[err_type] = {"all": pooled, "mean": float(np.mean([per_obj[o] for o in with_targets]))}
            for o in with_targets:
                ar[err_type][str(o)] = per_obj[o]
        rows = {r["name"]: r for r in metrics["rows"]}
        worst_ar = {}
        for err_type in ["mssd", "mspd", "vsd"]:
            field = "ar_" + err_type
            worst_ar[field] = 0.0
            for name, tk in ar[err_type].items():
                mine = rows.get(name, {}).get(field)
                if mine is None:
                    fails.add("metrics.json", "rows[%s].%s" % (name, field), "%.6f" % tk, "absent")
                    continue
                worst_ar[field] = max(worst_ar[field], abs(mine - tk))
                # VSD: two flipped (tau, threshold) decisions of the 100 per target allowed
                # where that is more than the printed digit (rows of few targets).
                n = rows.get(name, {}).get("targets", 1) or 1
                tol = max(AR_TOL, 2.0 / (100 * n)) if err_type == "vsd" else AR_EXACT
                fails.check(abs(mine - tk) <= tol, "metrics.json", "rows[%s].%s" % (name, field),
                            "%.6f (toolkit scoring) +- %g" % (tk, tol), "%.6f" % mine)
        print("%d targets, %d estimates; largest |difference| (relative where > 1): %s" % (
            len(target_rows), len(ests), ", ".join("%s %.3g" % kv for kv in worst.items())))
        print("AR (pooled 'all' row): %s; largest |AR difference| over rows: %s" % (
            ", ".join("%s toolkit %.6f project %.6f" % (t, ar[t]["all"], rows["all"]["ar_" + t])
                      for t in ar), ", ".join("%s %.3g" % kv for kv in worst_ar.items())))
    fails.report_and_exit("pose_errors", started)


if __name__ == "__main__":
    main()
