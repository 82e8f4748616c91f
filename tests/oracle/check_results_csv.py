#!/usr/bin/env python3
"""Check 5: scripts/check_results_bop19.py's logic accepts the results CSV of `rdpn-train eval`.

`rdpn-train eval --baseline` runs on a small split of a dataset folder whose name has '_' and
'-' (the file name must still parse). The CSV must pass inout.check_bop_results (what
check_results_bop19.py runs: load_bop_results + check_consistent_timings); its name must parse
with inout.parse_result_filename to the method, the dataset folder's name without '_' / '-',
and the split (test_pbr -> split "test", type "pbr"); every row must be a pose of an object of
that image's GT (R a rotation, t finite, score and time finite, time >= 0 and one per image), and
every target (inout.get_im_targets, visib_fract >= 0.1) must have the inst_count estimates
eval_calc_errors.py asks for without --skip_missing.
"""
import glob
import math
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import oracle_common as oc  # noqa: E402


def main():
    started = time.time()
    args = oc.parse_args(__doc__, need_train=True)
    oc.import_toolkit(args.shared)
    import numpy as np
    from bop_toolkit_lib import inout

    fails = oc.Failures()
    with oc.TempDir(args, "results_csv") as root:
        data, split = oc.make_split(args, root, split="test_pbr", scenes=2, views=3, seed=31,
                                    data_name="my_set-2")
        out = os.path.join(root, "eval")
        oc.run([args.train, "eval", "--baseline", split, "--dataset", data, "--split", "test_pbr",
                "--out", out, "--quiet", "--overlays", "0", "--no-vsd"], "rdpn-train eval --baseline")
        csvs = [p for p in glob.glob(os.path.join(out, "*.csv")) if not p.endswith("targets.csv")]
        if len(csvs) != 1:
            print("FAIL: %s: expected one BOP results CSV besides targets.csv, found %s" % (out, csvs))
            sys.exit(oc.FAIL)
        path = csvs[0]
        name = os.path.basename(path)
        ok, msg = inout.check_bop_results(path, version="bop19")
        fails.check(ok and msg == "OK", path, "inout.check_bop_results", "(True, 'OK')", (ok, msg))
        parsed = inout.parse_result_filename(name)
        expected = (name[:-4], "baseline", "myset2", "test", "pbr", "csv")
        fails.check(tuple(parsed) == expected, name, "inout.parse_result_filename", expected,
                    tuple(parsed))
        ests = inout.load_bop_results(path, version="bop19")
        fails.check(len(ests) > 0, path, "estimates", "> 0", 0)
        _, _, times, available = inout.check_consistent_timings(ests, "im_id")
        fails.check(available, path, "time", "every row >= 0 (times available)", "some < 0")
        gts, infos = {}, {}
        for sdir in oc.scene_dirs(split):
            sid = int(os.path.basename(sdir))
            gts[sid] = inout.load_scene_gt(os.path.join(sdir, "scene_gt.json"))
            infos[sid] = inout.load_json(os.path.join(sdir, "scene_gt_info.json"), keys_to_int=True)
        counts = {}
        for i, e in enumerate(ests):
            where = "%s row %d (scene %d im %d obj %d)" % (name, i + 2, e["scene_id"], e["im_id"],
                                                          e["obj_id"])
            R, t = e["R"], e["t"]
            fails.check(np.allclose(R.T @ R, np.eye(3), atol=1e-6) and abs(np.linalg.det(R) - 1) < 1e-6,
                        where, "R", "a rotation (orthonormal to 1e-6, det 1)", R.ravel().tolist())
            fails.check(np.all(np.isfinite(t)) and t[2, 0] > 0, where, "t", "finite, z > 0 (mm)",
                        t.ravel().tolist())
            fails.check(math.isfinite(e["score"]) and math.isfinite(e["time"]) and e["time"] >= 0,
                        where, "score, time", "finite, time >= 0", (e["score"], e["time"]))
            im_gt = gts.get(e["scene_id"], {}).get(e["im_id"])
            fails.check(im_gt is not None and any(g["obj_id"] == e["obj_id"] for g in im_gt),
                        where, "scene_id, im_id, obj_id", "an object of that image's scene_gt.json",
                        "none")
            key = (e["scene_id"], e["im_id"], e["obj_id"])
            counts[key] = counts.get(key, 0) + 1
        n_targets = 0
        for sid in gts:
            for im_id in gts[sid]:
                for obj, t in inout.get_im_targets(gts[sid][im_id], infos[sid][im_id], 0.1).items():
                    n_targets += 1
                    have = counts.get((sid, im_id, obj), 0)
                    fails.check(have >= t["inst_count"], name, "estimates of scene %d im %d obj %d"
                                % (sid, im_id, obj), ">= inst_count %d (eval_calc_errors.py)" %
                                t["inst_count"], have)
        print("%s: check_bop_results %s; parsed %s; %d estimates in %d images for %d targets" % (
            name, (ok, msg), tuple(parsed[1:]), len(ests), len(times), n_targets))
    fails.report_and_exit("results_csv", started)


if __name__ == "__main__":
    main()
