#!/usr/bin/env python3
"""Compares the label files of one split written twice, as version 1 and as a compact version.

    compare_label_versions.py DATASET_V1 DATASET_V2 SPLIT

Prints the bytes per label file of each (mean, median, largest) and their ratio, and checks every
map of every compact file (version 2, 3 or 4, as its header says) against the version-1 file bit for
bit: instance, region, depth and obj as decoded by tests/oracle/oracle_common.read_exr_channels
(numpy, not the project's reader), the residuals derived here in float32 as
obj - anchor[region - 1] with the anchors of DATASET_V2/models/anchors.json (or of the C++
reader's default K = 32 FPS when there is none: then only the stored maps are compared). A
version-3 or -4 file's depth must be version 1's inside the union of the frame's mask/ silhouettes and
0 outside. Exit status 1 when any bit differs.
"""
import json
import os
import statistics
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests", "oracle"))
import oracle_common as oc  # noqa: E402


def label_version(path):
    """rdpnLabelVersion of a label file's header (1 without the attribute)."""
    with open(path, "rb") as f:
        head = f.read(4096)
    key = b"rdpnLabelVersion\0int\0"
    at = head.find(key)
    return 1 if at < 0 else int.from_bytes(head[at + len(key) + 4:at + len(key) + 8], "little")


def silhouette_union(scene_dir, im_id, count):
    """The union of the frame's amodal masks (mask/), HxW bool."""
    try:
        import imageio.v2 as imageio  # what the BOP toolkit reads PNGs with
    except ImportError:
        import imageio
    union = None
    for g in range(count):
        m = imageio.imread(os.path.join(scene_dir, "mask", "%06d_%06d.png" % (im_id, g))) > 0
        union = m if union is None else union | m
    return union


def main():
    v1, v2, split = sys.argv[1:4]
    anchors_file = os.path.join(v2, "models", "anchors.json")
    anchors = None
    if os.path.exists(anchors_file):
        with open(anchors_file) as f:
            anchors = {int(k): np.array(v, dtype=np.float64).astype(np.float32)
                       for k, v in json.load(f).items()}
    sizes = {1: [], 2: []}
    frames = differing = dropped = 0
    versions = set()
    for scene in sorted(os.listdir(os.path.join(v1, split))):
        with open(os.path.join(v2, split, scene, "scene_gt.json")) as f:
            gt = json.load(f)
        labels = os.path.join(split, scene, "labels")
        for name in sorted(os.listdir(os.path.join(v1, labels))):
            a_path, b_path = os.path.join(v1, labels, name), os.path.join(v2, labels, name)
            sizes[1].append(os.path.getsize(a_path))
            sizes[2].append(os.path.getsize(b_path))
            a, b = oc.read_exr_channels(a_path), oc.read_exr_channels(b_path)
            version = label_version(b_path)
            versions.add(version)
            instances = gt[str(int(name.split(".")[0]))]
            if version >= 3:
                inside = silhouette_union(os.path.join(v2, split, scene),
                                          int(name.split(".")[0]), len(instances))
                dropped += int(((a["depth"] != 0) & ~inside).sum())
                a = dict(a)
                a["depth"] = np.where(inside, a["depth"], np.float32(0)).astype(np.float32)
            bad = [m for m in ["instance", "region", "depth", "obj.X", "obj.Y", "obj.Z"]
                   if a[m].view(np.uint32).tobytes() != b[m].view(np.uint32).tobytes()]
            if anchors is not None:
                obj = np.stack([b["obj.X"], b["obj.Y"], b["obj.Z"]], axis=-1)
                residual = np.zeros_like(obj)
                for i, inst in enumerate(instances):
                    at = b["instance"] == i + 1
                    if at.any():
                        residual[at] = obj[at] - anchors[inst["obj_id"]][b["region"][at] - 1]
                for axis, m in enumerate(["residual.X", "residual.Y", "residual.Z"]):
                    if residual[..., axis].tobytes() != a[m].astype(np.float32).tobytes():
                        bad.append(m)
            frames += 1
            if bad:
                differing += 1
                print("%s: differs in %s" % (b_path, ", ".join(bad)))
    compact = "version " + "/".join(str(v) for v in sorted(versions))
    for key, label in ((1, "version 1"), (2, compact)):
        s = sizes[key]
        print("%s: %d files, mean %.0f KB, median %.0f KB, largest %.0f KB" % (
            label, len(s), statistics.mean(s) / 1024, statistics.median(s) / 1024,
            max(s) / 1024))
    print("%s / version 1: %.3f of the bytes (%.2fx smaller)" % (
        compact, sum(sizes[2]) / sum(sizes[1]), sum(sizes[1]) / sum(sizes[2])))
    if versions & {3, 4}:
        print("versions 3 and 4: %.0f background depths per frame dropped (outside every silhouette)" %
              (dropped / max(frames, 1)))
    checked = "every map, residuals derived from anchors.json" if anchors is not None else \
        "the stored maps (no anchors.json)"
    print("bit-identical (%s): %d of %d frames" % (checked, frames - differing, frames))
    return 1 if differing else 0


if __name__ == "__main__":
    sys.exit(main())
