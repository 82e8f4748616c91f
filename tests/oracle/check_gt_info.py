#!/usr/bin/env python3
"""Check 2: the toolkit's calc_gt_info.py and calc_gt_masks.py logic reproduce the project's
scene_gt_info.json, mask/ and mask_visib/ of a split rendered by `rdpn-render scenes`.

For every instance of every image, as calc_gt_info.py does: the toolkit's vispy renderer draws
the object at its GT pose on a 3W x 3H canvas (principal point + (W, H)), the crop is converted
to distances (misc.depth_im_to_dist_im_fast), visibility.estimate_visib_mask_gt (bop19, delta
15 mm) against the split's depth PNG gives the visible mask, misc.calc_2d_bbox the boxes; as
calc_gt_masks.py does, the toolkit renders mask/ on a W x H canvas and takes mask_visib the same
way. These are compared with the project's files.

--convention bop-toolkit: the split is rendered with `--pixel-convention bop-toolkit` and the
toolkit gets the unmodified K (its own half-pixel convention). --convention opencv: the split
is rendered with the project's default and the toolkit gets cx + 0.5, cy + 0.5 (like with like).

Tolerances (pixels that differ per instance, px counts, box sides) were measured on this data
(see tests/oracle/README.md): OpenGL rasterisation (float32 vertex transform, pixel-centre
coverage with the top-left rule) and Embree ray casting agree except on pixel centres that lie
within float rounding of a triangle edge of the silhouette.
"""
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import oracle_common as oc  # noqa: E402

# Measured (README: 160 instances, 40 images, default convention): mask/ differs from the
# toolkit's by 0 or 1 pixel per instance, px_count_all / px_count_valid by -1..1, bbox_obj by
# <= 1 px. Tolerances: 3 pixels per instance for masks and px counts, 1 px per box coordinate;
# visib_fract follows from the counts: (3 + 3 visib_fract) / px_count_all.
TOL = {"mask_px": 3, "count_px": 3, "bbox_px": 1}


def main():
    started = time.time()
    import argparse

    pre = argparse.ArgumentParser(add_help=False)
    pre.add_argument("--convention", choices=["opencv", "bop-toolkit"], default="opencv")
    # Diagnostic only (not used by CTest): the toolkit's principal point regardless of the split's
    # convention, e.g. to measure what the half-pixel shift alone changes.
    pre.add_argument("--toolkit-principal", choices=["auto", "unmodified", "shifted"],
                     default="auto")
    known, rest = pre.parse_known_args()
    sys.argv = [sys.argv[0]] + rest
    args = oc.parse_args(__doc__)
    conv = known.convention
    name = "gt_info_" + conv.replace("-", "_")
    oc.import_toolkit(args.shared, renderer=True)
    import numpy as np
    from bop_toolkit_lib import inout, misc, visibility

    extra = []
    if conv == "bop-toolkit":
        if not oc.has_pixel_convention(args.render, "scenes"):
            print("FAIL: %s: `%s scenes --help` has no --pixel-convention option: expected "
                  "'--pixel-convention bop-toolkit' (issue: BOP files that the BOP toolkit "
                  "reproduces), found none" % (name, args.render))
            sys.exit(oc.FAIL)
        extra = ["--pixel-convention", "bop-toolkit"]
    half = 0.5 if conv == "opencv" else 0.0
    if known.toolkit_principal != "auto":
        half = 0.5 if known.toolkit_principal == "shifted" else 0.0
        name += "_toolkit_" + known.toolkit_principal
    tol = TOL
    fails = oc.Failures()
    with oc.TempDir(args, name) as root:
        data, split = oc.make_split(args, root, scenes=2, views=3, extra=extra)
        models = os.path.join(data, "models")
        cam = oc.load_json(os.path.join(data, "camera.json"))
        W, H = int(cam["width"]), int(cam["height"])
        paths = oc.model_paths(models)
        ren_large = oc.toolkit_renderer(3 * W, 3 * H, paths)
        ren = oc.toolkit_renderer(W, H, paths)
        stats = {k: [] for k in ["mask_px", "visib_px", "mask_small_px", "all", "valid", "visib",
                                 "fract", "bbox_obj", "bbox_visib", "visib_px_not_edge"]}
        instances = 0
        for sdir in oc.scene_dirs(split):
            scene_gt = inout.load_scene_gt(os.path.join(sdir, "scene_gt.json"))
            scene_cam = inout.load_scene_camera(os.path.join(sdir, "scene_camera.json"))
            info_path = os.path.join(sdir, "scene_gt_info.json")
            gt_info = inout.load_json(info_path, keys_to_int=True)
            for im_id in sorted(scene_gt):
                K = scene_cam[im_id]["cam_K"]
                fx, fy, cx, cy = K[0, 0], K[1, 1], K[0, 2], K[1, 2]
                depth = inout.load_depth(os.path.join(sdir, "depth", "%06d.png" % im_id))
                depth *= scene_cam[im_id]["depth_scale"]
                dist_im = misc.depth_im_to_dist_im_fast(depth, K)
                for gt_id, gt in enumerate(scene_gt[im_id]):
                    instances += 1
                    where = "%s/scene_gt_info.json[%d][%d]" % (os.path.basename(sdir), im_id, gt_id)
                    # calc_gt_info.py
                    dl = ren_large.render_object(gt["obj_id"], gt["cam_R_m2c"], gt["cam_t_m2c"],
                                                 fx, fy, cx + W + half, cy + H + half)["depth"]
                    dgt = dl[H:2 * H, W:2 * W]
                    dist_gt = misc.depth_im_to_dist_im_fast(dgt, K)
                    visib = visibility.estimate_visib_mask_gt(dist_im, dist_gt, 15,
                                                              visib_mode="bop19")
                    mask_large = dl > 0
                    px_all = int(mask_large.sum())
                    px_valid = int(np.sum(dist_im[dist_gt > 0] > 0))
                    px_visib = int(visib.sum())
                    fract = px_visib / float(px_all) if px_all > 0 else 0.0
                    bbox = [-1, -1, -1, -1]
                    bbox_visib = [-1, -1, -1, -1]
                    if px_visib > 0:
                        ys, xs = mask_large.nonzero()
                        bbox = [int(e) for e in misc.calc_2d_bbox(xs - W, ys - H, (W, H))]
                        ys, xs = visib.nonzero()
                        bbox_visib = [int(e) for e in misc.calc_2d_bbox(xs, ys, (W, H))]
                    # calc_gt_masks.py (its own W x H renderer)
                    ds = ren.render_object(gt["obj_id"], gt["cam_R_m2c"], gt["cam_t_m2c"],
                                           fx, fy, cx + half, cy + half)["depth"]
                    dist_s = misc.depth_im_to_dist_im_fast(ds, K)
                    mask_tk = dist_s > 0
                    visib_tk = visibility.estimate_visib_mask_gt(dist_im, dist_s, 15,
                                                                 visib_mode="bop19")

                    mine = gt_info[im_id][gt_id]
                    mpath = os.path.join(sdir, "mask", "%06d_%06d.png" % (im_id, gt_id))
                    vpath = os.path.join(sdir, "mask_visib", "%06d_%06d.png" % (im_id, gt_id))
                    mask_p = oc.load_mask(mpath)
                    visib_p = oc.load_mask(vpath)
                    d_mask = int(np.sum(mask_p != mask_tk))
                    d_visib = int(np.sum(visib_p != visib_tk))
                    d_mask_small = int(np.sum(mask_tk != (dgt > 0)))
                    stats["mask_px"].append(d_mask)
                    stats["visib_px"].append(d_visib)
                    stats["mask_small_px"].append(d_mask_small)
                    d_all = mine["px_count_all"] - px_all
                    d_valid = mine["px_count_valid"] - px_valid
                    d_vis = mine["px_count_visib"] - px_visib
                    stats["all"].append(d_all)
                    stats["valid"].append(d_valid)
                    stats["visib"].append(d_vis)
                    stats["fract"].append(abs(mine["visib_fract"] - fract))
                    stats["bbox_obj"].append(max(abs(a - b) for a, b in zip(mine["bbox_obj"], bbox)))
                    stats["bbox_visib"].append(
                        max(abs(a - b) for a, b in zip(mine["bbox_visib"], bbox_visib)))
                    # Visible-mask differences away from the silhouette edge: not rasterisation.
                    edge = mask_tk ^ mask_p
                    import scipy.ndimage as ndi

                    near_edge = ndi.binary_dilation(edge, iterations=1) if edge.any() else edge
                    stats["visib_px_not_edge"].append(int(np.sum((visib_p != visib_tk) & ~near_edge)))

                    lim_mask = tol["mask_px"]
                    fails.check(d_mask <= lim_mask, mpath, "pixels differing from the toolkit's "
                                "calc_gt_masks mask", "<= %g" % lim_mask, d_mask)
                    fails.check(d_visib <= lim_mask, vpath, "pixels differing from the toolkit's "
                                "calc_gt_masks mask_visib", "<= %g" % lim_mask, d_visib)
                    lim_count = tol["count_px"]
                    for field, mine_v, tk in [("px_count_all", mine["px_count_all"], px_all),
                                              ("px_count_valid", mine["px_count_valid"], px_valid),
                                              ("px_count_visib", mine["px_count_visib"], px_visib)]:
                        fails.check(abs(mine_v - tk) <= lim_count, where, field,
                                    "%d (toolkit) +- %g" % (tk, lim_count), mine_v)
                    lim_fract = (lim_count * (1 + fract)) / px_all if px_all > 0 else 0
                    fails.check(abs(mine["visib_fract"] - fract) <= lim_fract + 1e-12, where,
                                "visib_fract", "%.6f (toolkit) +- %.2g" % (fract, lim_fract),
                                "%.6f" % mine["visib_fract"])
                    for field, tk in [("bbox_obj", bbox), ("bbox_visib", bbox_visib)]:
                        ok = (mine[field] == tk) if -1 in tk or -1 in mine[field] else \
                            max(abs(a - b) for a, b in zip(mine[field], tk)) <= tol["bbox_px"]
                        fails.check(ok, where, field, "%s (toolkit) +- %d px" % (tk, tol["bbox_px"]),
                                    mine[field])
        print("convention %s: %d instances in %d images compared; toolkit renderer given %s" % (
            conv, instances, sum(len(inout.load_scene_gt(os.path.join(s, "scene_gt.json")))
                                 for s in oc.scene_dirs(split)),
            "cx + 0.5, cy + 0.5" if half else "the unmodified K"))
        print("  mask/ pixels != toolkit per instance:       %s  histogram %s" % (
            oc.percentiles(stats["mask_px"]), oc.histogram(stats["mask_px"])))
        print("  mask_visib/ pixels != toolkit per instance: %s  histogram %s" % (
            oc.percentiles(stats["visib_px"]), oc.histogram(stats["visib_px"])))
        print("  of which not next to a mask/ difference:    %s" % oc.histogram(
            stats["visib_px_not_edge"]))
        print("  toolkit W x H vs 3W x 3H canvas crop, px:   %s" % oc.histogram(stats["mask_small_px"]))
        for k in ["all", "valid", "visib"]:
            print("  px_count_%-6s project - toolkit:         histogram %s" % (k, oc.histogram(stats[k])))
        print("  |visib_fract| difference:                   %s" % oc.percentiles(stats["fract"]))
        print("  bbox_obj max |difference| px:               histogram %s" % oc.histogram(stats["bbox_obj"]))
        print("  bbox_visib max |difference| px:             histogram %s" % oc.histogram(stats["bbox_visib"]))
        if instances == 0:
            fails.add(split, "instances", "> 0", 0)
    fails.report_and_exit(name, started)


if __name__ == "__main__":
    main()
