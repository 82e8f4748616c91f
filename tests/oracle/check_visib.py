#!/usr/bin/env python3
"""Check 3: the toolkit's visibility rule on the project's own renders reproduces mask_visib/.

A split is rendered by `rdpn-render scenes` (clean depth). The project's amodal render of each
instance is obtained from the project itself: a split `amodal` gets one image per instance (the
same depth PNG and K, scene_gt.json holding that instance alone), `rdpn-render labels` renders
it, and the `depth` channel of its label EXR is the instance's amodal depth (camera z, mm).
Then visibility.estimate_visib_mask_gt(dist(depth PNG), dist(amodal depth), 15, "bop19") with
misc.depth_im_to_dist_im_fast must give mask_visib/ pixel for pixel, mask/ must be the amodal
depth > 0, and px_count_visib / visib_fract / bbox_visib of scene_gt_info.json must follow (exact:
same renderer, same rule). The same holds for the files that `rdpn-render labels` (default
--visibility) writes for the split again from its depth PNGs.
"""
import json
import os
import shutil
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import oracle_common as oc  # noqa: E402


def amodal_split(split, out_split):
    """One image per instance: im_id' = 1000 im_id + gt_id. Returns {(scene, im, gt): (scene, im')}."""
    index = {}
    for sdir in oc.scene_dirs(split):
        scene = os.path.basename(sdir)
        gt = oc.load_json(os.path.join(sdir, "scene_gt.json"))
        cam = oc.load_json(os.path.join(sdir, "scene_camera.json"))
        odir = os.path.join(out_split, scene)
        os.makedirs(os.path.join(odir, "rgb"))
        os.makedirs(os.path.join(odir, "depth"))
        ogt, ocam = {}, {}
        for im, insts in gt.items():
            for g, inst in enumerate(insts):
                new = 1000 * int(im) + g
                ogt[str(new)] = [inst]
                ocam[str(new)] = cam[im]
                for kind in ["rgb", "depth"]:
                    os.symlink(os.path.join(sdir, kind, "%06d.png" % int(im)),
                               os.path.join(odir, kind, "%06d.png" % new))
                index[(scene, int(im), g)] = new
        with open(os.path.join(odir, "scene_gt.json"), "w") as f:
            json.dump(ogt, f)
        with open(os.path.join(odir, "scene_camera.json"), "w") as f:
            json.dump(ocam, f)
    return index


def compare(split, amodal, index, label, fails, stats):
    import numpy as np
    from bop_toolkit_lib import inout, misc, visibility

    for sdir in oc.scene_dirs(split):
        scene = os.path.basename(sdir)
        scene_gt = inout.load_scene_gt(os.path.join(sdir, "scene_gt.json"))
        scene_cam = inout.load_scene_camera(os.path.join(sdir, "scene_camera.json"))
        info = inout.load_json(os.path.join(sdir, "scene_gt_info.json"), keys_to_int=True)
        for im_id in sorted(scene_gt):
            K = scene_cam[im_id]["cam_K"]
            depth = inout.load_depth(os.path.join(sdir, "depth", "%06d.png" % im_id))
            depth *= scene_cam[im_id]["depth_scale"]
            dist_im = misc.depth_im_to_dist_im_fast(depth, K)
            for gt_id in range(len(scene_gt[im_id])):
                new = index[(scene, im_id, gt_id)]
                exr = oc.read_exr_channels(os.path.join(amodal, scene, "labels", "%06d.exr" % new))
                d_model = exr["depth"].astype(np.float64)
                dist_model = misc.depth_im_to_dist_im_fast(d_model, K)
                visib = visibility.estimate_visib_mask_gt(dist_im, dist_model, 15,
                                                          visib_mode="bop19")
                mpath = os.path.join(sdir, "mask", "%06d_%06d.png" % (im_id, gt_id))
                vpath = os.path.join(sdir, "mask_visib", "%06d_%06d.png" % (im_id, gt_id))
                mask_p = oc.load_mask(mpath)
                visib_p = oc.load_mask(vpath)
                d_mask = int(np.sum(mask_p != (d_model > 0)))
                d_visib = int(np.sum(visib_p != visib))
                # How close to the 15 mm threshold the differing pixels are.
                diff = dist_model.astype(np.float32) - dist_im.astype(np.float32)
                if d_visib:
                    stats["margin"] += list(np.abs(diff[visib_p != visib] - 15))
                stats["visib_px"].append(d_visib)
                stats["mask_px"].append(d_mask)
                stats["occluded_px"].append(int(np.sum(mask_p & ~visib)))
                fails.check(d_mask == 0, vpath.replace("mask_visib", "mask"),
                            "pixels != amodal depth > 0 of the project's render", 0, d_mask)
                fails.check(d_visib == 0, vpath, "pixels != toolkit estimate_visib_mask_gt (bop19, "
                            "15 mm) on the depth PNG and the project's amodal render", 0, d_visib)
                mine = info[im_id][gt_id]
                where = "%s %s/scene_gt_info.json[%d][%d]" % (label, scene, im_id, gt_id)
                px_visib = int(visib.sum())
                fails.check(mine["px_count_visib"] == px_visib, where, "px_count_visib", px_visib,
                            mine["px_count_visib"])
                if mine["px_count_all"] > 0:
                    fract = px_visib / float(mine["px_count_all"])
                    fails.check(abs(mine["visib_fract"] - fract) < 1e-9, where, "visib_fract",
                                "%.9f" % fract, "%.9f" % mine["visib_fract"])
                bbox_visib = [-1, -1, -1, -1]
                if px_visib > 0:
                    ys, xs = visib.nonzero()
                    bbox_visib = [int(e) for e in misc.calc_2d_bbox(xs, ys)]
                fails.check(mine["bbox_visib"] == bbox_visib, where, "bbox_visib", bbox_visib,
                            mine["bbox_visib"])
                if px_visib == 0:
                    fails.check(mine["bbox_obj"] == [-1, -1, -1, -1], where,
                                "bbox_obj (px_count_visib = 0, as calc_gt_info.py)",
                                [-1, -1, -1, -1], mine["bbox_obj"])


def main():
    started = time.time()
    args = oc.parse_args(__doc__)
    oc.import_toolkit(args.shared)
    fails = oc.Failures()
    with oc.TempDir(args, "visib") as root:
        data, split = oc.make_split(args, root, scenes=3, views=3, seed=5)
        amodal = os.path.join(data, "amodal")
        index = amodal_split(split, amodal)
        oc.run([args.render, "labels", "--dataset", data, "--split", "amodal", "--threads", "2"],
               "rdpn-render labels (amodal renders, %d instances)" % len(index))
        # The same split labelled again by `labels` (default --visibility) from its depth PNGs.
        again = os.path.join(data, "again")
        shutil.copytree(split, again, symlinks=True)
        for sdir in oc.scene_dirs(again):
            for sub in ["mask", "mask_visib", "labels"]:
                shutil.rmtree(os.path.join(sdir, sub), ignore_errors=True)
            os.remove(os.path.join(sdir, "scene_gt_info.json"))
        oc.run([args.render, "labels", "--dataset", data, "--split", "again", "--threads", "2"],
               "rdpn-render labels (the split again)")
        for label, s in [("scenes", split), ("labels", again)]:
            stats = {"visib_px": [], "mask_px": [], "occluded_px": [], "margin": []}
            compare(s, amodal, index, label, fails, stats)
            print("%s: %d instances; mask_visib/ pixels != toolkit rule per instance: histogram %s;"
                  " mask/ != amodal: histogram %s; occluded pixels (mask and not visible) %s" % (
                      label, len(stats["visib_px"]), oc.histogram(stats["visib_px"]),
                      oc.histogram(stats["mask_px"]), oc.percentiles(stats["occluded_px"])))
            if stats["margin"]:
                print("  | d_model - d_test - 15 mm | at differing pixels: %s" %
                      oc.percentiles(stats["margin"]))
    fails.report_and_exit("visib", started)


if __name__ == "__main__":
    main()
