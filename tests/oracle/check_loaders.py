#!/usr/bin/env python3
"""Check 1: the toolkit's loaders (bop_toolkit_lib/inout.py) read every file of a split rendered
by `rdpn-render scenes` and of the same split labelled again by `rdpn-render labels`.

Per file: camera.json (load_cam_params), models/models_info.json (load_json keys_to_int; the
fields the toolkit's scripts read, symmetries through misc.get_symmetry_transformations),
models/obj_*.ply (load_ply: pts, faces, normals), and per scene scene_gt.json (load_scene_gt),
scene_camera.json (load_scene_camera), scene_gt_info.json (load_json keys_to_int), every
depth/*.png (load_depth), rgb/*.png, mask/*.png, mask_visib/*.png (load_im). What was loaded is
checked against the BOP format (shapes, types, ranges, one mask per instance, an image per
entry) and the loaded values against each other (image size, depth_scale, px counts vs masks).
"""
import os
import shutil
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import oracle_common as oc  # noqa: E402

GT_INFO_FIELDS = ["bbox_obj", "bbox_visib", "px_count_all", "px_count_valid", "px_count_visib",
                  "visib_fract"]
MODEL_FIELDS = ["diameter", "min_x", "min_y", "min_z", "size_x", "size_y", "size_z"]


def check_models(models, fails, counts):
    import numpy as np
    from bop_toolkit_lib import inout, misc

    info_path = os.path.join(models, "models_info.json")
    info = inout.load_json(info_path, keys_to_int=True)
    fails.check(len(info) > 0, info_path, "objects", "> 0", len(info))
    for obj_id, mi in info.items():
        for field in MODEL_FIELDS:
            fails.check(field in mi and np.isfinite(float(mi[field])), info_path,
                        "%d.%s" % (obj_id, field), "a number", mi.get(field))
        ply = os.path.join(models, "obj_%06d.ply" % obj_id)
        model = inout.load_ply(ply)
        counts["ply"] += 1
        pts = model["pts"]
        fails.check(pts.ndim == 2 and pts.shape[1] == 3 and pts.shape[0] > 3, ply, "pts",
                    "N x 3", pts.shape)
        fails.check(model["faces"].ndim == 2 and model["faces"].shape[1] == 3 and
                    model["faces"].max() < pts.shape[0], ply, "faces", "M x 3 vertex indices",
                    model["faces"].shape)
        if model.get("normals") is not None:
            n = np.linalg.norm(model["normals"], axis=1)
            fails.check(np.all(np.abs(n - 1) < 1e-3), ply, "normals", "unit length",
                        "norms %.4f..%.4f" % (n.min(), n.max()))
        # models_info.json against the points the toolkit loads (calc_model_info.py's fields).
        for i, axis in enumerate("xyz"):
            lo, size = pts[:, i].min(), pts[:, i].max() - pts[:, i].min()
            fails.check(abs(lo - mi["min_" + axis]) < 1e-3, info_path, "%d.min_%s" % (obj_id, axis),
                        "%.4f (min of load_ply pts)" % lo, mi["min_" + axis])
            fails.check(abs(size - mi["size_" + axis]) < 1e-3, info_path,
                        "%d.size_%s" % (obj_id, axis), "%.4f" % size, mi["size_" + axis])
        diam = misc.calc_pts_diameter2(pts) if pts.shape[0] < 6000 else None
        if diam is not None:
            fails.check(abs(diam - mi["diameter"]) < 1e-3 * max(1.0, diam), info_path,
                        "%d.diameter" % obj_id, "%.4f (misc.calc_pts_diameter2)" % diam,
                        mi["diameter"])
        syms = misc.get_symmetry_transformations(mi, max_sym_disc_step=0.01)
        for s in syms:
            R = s["R"]
            fails.check(np.allclose(R.T @ R, np.eye(3), atol=1e-6), info_path,
                        "%d symmetry" % obj_id, "a rotation", R.tolist())
    return info


def check_split(split, width, height, info, fails, counts, label):
    import numpy as np
    from bop_toolkit_lib import inout

    scenes = oc.scene_dirs(split)
    fails.check(len(scenes) > 0, split, "scene folders", "> 0", 0)
    for sdir in scenes:
        gt_path = os.path.join(sdir, "scene_gt.json")
        cam_path = os.path.join(sdir, "scene_camera.json")
        info_path = os.path.join(sdir, "scene_gt_info.json")
        scene_gt = inout.load_scene_gt(gt_path)
        scene_cam = inout.load_scene_camera(cam_path)
        gt_info = inout.load_json(info_path, keys_to_int=True)
        counts["json"] += 3
        fails.check(sorted(scene_gt) == sorted(scene_cam) == sorted(gt_info), sdir,
                    "image ids of scene_gt / scene_camera / scene_gt_info",
                    "the same", "%s / %s / %s" % (sorted(scene_gt), sorted(scene_cam), sorted(gt_info)))
        for im_id in sorted(scene_gt):
            cam = scene_cam[im_id]
            K = cam.get("cam_K")
            fails.check(K is not None and K.shape == (3, 3) and K[2, 2] == 1 and K[0, 0] > 0,
                        cam_path, "%d.cam_K" % im_id, "3 x 3 intrinsics", K)
            fails.check(cam.get("depth_scale", 0) > 0, cam_path, "%d.depth_scale" % im_id, "> 0",
                        cam.get("depth_scale"))
            if "cam_R_w2c" in cam:
                R = cam["cam_R_w2c"]
                fails.check(np.allclose(R.T @ R, np.eye(3), atol=1e-6), cam_path,
                            "%d.cam_R_w2c" % im_id, "a rotation", R.tolist())
            depth_path = os.path.join(sdir, "depth", "%06d.png" % im_id)
            depth = inout.load_depth(depth_path)
            counts["depth"] += 1
            fails.check(depth.shape == (height, width), depth_path, "shape (load_depth)",
                        (height, width), depth.shape)
            d_mm = depth * cam["depth_scale"]
            fails.check(np.all(d_mm >= 0) and d_mm.max() < 20000, depth_path, "depth (mm)",
                        "0..20000", "%.1f..%.1f" % (d_mm.min(), d_mm.max()))
            rgb_path = os.path.join(sdir, "rgb", "%06d.png" % im_id)
            if not os.path.exists(rgb_path):
                rgb_path = rgb_path[:-4] + ".jpg"
            rgb = inout.load_im(rgb_path)
            counts["rgb"] += 1
            fails.check(rgb.shape == (height, width, 3) and rgb.dtype == np.uint8, rgb_path,
                        "shape, dtype (load_im)", "(%d, %d, 3) uint8" % (height, width),
                        "%s %s" % (rgb.shape, rgb.dtype))
            insts = scene_gt[im_id]
            fails.check(len(gt_info[im_id]) == len(insts), info_path, "%d: entries" % im_id,
                        len(insts), len(gt_info[im_id]))
            for gt_id, gt in enumerate(insts):
                where = "%s %s[%d][%d]" % (label, gt_path, im_id, gt_id)
                R, t = gt["cam_R_m2c"], gt["cam_t_m2c"]
                fails.check(R.shape == (3, 3) and np.allclose(R.T @ R, np.eye(3), atol=1e-6) and
                            np.linalg.det(R) > 0, where, "cam_R_m2c", "a rotation", R.tolist())
                fails.check(t.shape == (3, 1) and t[2, 0] > 0, where, "cam_t_m2c",
                            "3 x 1, z > 0 (mm)", t.ravel().tolist())
                fails.check(gt["obj_id"] in info, where, "obj_id", "an id of models_info.json",
                            gt["obj_id"])
                if gt_id >= len(gt_info[im_id]):
                    continue
                gi = gt_info[im_id][gt_id]
                iwhere = "%s %s[%d][%d]" % (label, info_path, im_id, gt_id)
                for field in GT_INFO_FIELDS:
                    fails.check(field in gi, iwhere, field, "present", "absent")
                if not all(f in gi for f in GT_INFO_FIELDS):
                    continue
                masks = {}
                for kind in ["mask", "mask_visib"]:
                    mpath = os.path.join(sdir, kind, "%06d_%06d.png" % (im_id, gt_id))
                    m = inout.load_im(mpath)
                    counts[kind] += 1
                    fails.check(m.shape == (height, width) and set(np.unique(m)) <= {0, 255},
                                mpath, "shape, values (load_im)", "(%d, %d), {0, 255}" % (
                                    height, width), "%s, %s" % (m.shape, np.unique(m)[:5]))
                    masks[kind] = m > 0
                vis = int(masks["mask_visib"].sum())
                fails.check(gi["px_count_visib"] == vis, iwhere, "px_count_visib",
                            "%d (pixels of mask_visib)" % vis, gi["px_count_visib"])
                fails.check(not np.any(masks["mask_visib"] & ~masks["mask"]), iwhere,
                            "mask_visib inside mask", "true", "false")
                fails.check(gi["px_count_all"] >= int(masks["mask"].sum()), iwhere, "px_count_all",
                            ">= %d (pixels of mask in the image)" % masks["mask"].sum(),
                            gi["px_count_all"])
                fails.check(0 <= gi["visib_fract"] <= 1, iwhere, "visib_fract", "0..1",
                            gi["visib_fract"])
                for field in ["bbox_obj", "bbox_visib"]:
                    b = gi[field]
                    fails.check(len(b) == 4 and all(isinstance(v, int) for v in b), iwhere, field,
                                "4 integers", b)
                if vis == 0:
                    fails.check(gi["bbox_visib"] == [-1, -1, -1, -1], iwhere, "bbox_visib",
                                "[-1, -1, -1, -1] (nothing visible)", gi["bbox_visib"])
                    fails.check(gi["bbox_obj"] == [-1, -1, -1, -1], iwhere, "bbox_obj",
                                "[-1, -1, -1, -1] (nothing visible, as calc_gt_info.py)",
                                gi["bbox_obj"])


def main():
    started = time.time()
    args = oc.parse_args(__doc__)
    oc.import_toolkit(args.shared)
    from bop_toolkit_lib import inout

    fails = oc.Failures()
    with oc.TempDir(args, "loaders") as root:
        data, split = oc.make_split(args, root, scenes=2, views=3, seed=11)
        again = os.path.join(data, "relabelled")
        shutil.copytree(split, again)
        for sdir in oc.scene_dirs(again):
            for sub in ["mask", "mask_visib", "labels"]:
                shutil.rmtree(os.path.join(sdir, sub), ignore_errors=True)
            os.remove(os.path.join(sdir, "scene_gt_info.json"))
        oc.run([args.render, "labels", "--dataset", data, "--split", "relabelled", "--threads",
                "2"], "rdpn-render labels")
        cam_path = os.path.join(data, "camera.json")
        cam = inout.load_cam_params(cam_path)
        W, H = int(cam["im_size"][0]), int(cam["im_size"][1])
        fails.check(cam["K"].shape == (3, 3) and cam["depth_scale"] > 0, cam_path,
                    "K, depth_scale (load_cam_params)", "3 x 3, > 0",
                    "%s, %s" % (cam["K"].shape, cam.get("depth_scale")))
        counts = {k: 0 for k in ["ply", "json", "depth", "rgb", "mask", "mask_visib"]}
        info = check_models(os.path.join(data, "models"), fails, counts)
        for label, s in [("scenes", split), ("labels", again)]:
            check_split(s, W, H, info, fails, counts, label)
        print("loaded: camera.json, models_info.json, %s" % ", ".join(
            "%d %s" % (v, k) for k, v in counts.items()))
    fails.report_and_exit("loaders", started)


if __name__ == "__main__":
    main()
