#!/usr/bin/env python3
"""Compares the label files of one split written twice, as version 1 and as version 2.

    compare_label_versions.py DATASET_V1 DATASET_V2 SPLIT

Prints the bytes per label file of each version (mean, median, largest) and their ratio, and
checks every map of every version-2 file against the version-1 file bit for bit: instance,
region, depth and obj as decoded by tests/oracle/oracle_common.read_exr_channels (numpy, not the
project's reader), the residuals derived here in float32 as obj - anchor[region - 1] with the
anchors of DATASET_V2/models/anchors.json (or of the C++ reader's default K = 32 FPS when there is
none: then only the stored maps are compared). Exit status 1 when any bit differs.
"""
import json
import os
import statistics
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests", "oracle"))
import oracle_common as oc  # noqa: E402


def main():
    v1, v2, split = sys.argv[1:4]
    anchors_file = os.path.join(v2, "models", "anchors.json")
    anchors = None
    if os.path.exists(anchors_file):
        with open(anchors_file) as f:
            anchors = {int(k): np.array(v, dtype=np.float64).astype(np.float32)
                       for k, v in json.load(f).items()}
    sizes = {1: [], 2: []}
    frames = differing = 0
    for scene in sorted(os.listdir(os.path.join(v1, split))):
        with open(os.path.join(v2, split, scene, "scene_gt.json")) as f:
            gt = json.load(f)
        labels = os.path.join(split, scene, "labels")
        for name in sorted(os.listdir(os.path.join(v1, labels))):
            a_path, b_path = os.path.join(v1, labels, name), os.path.join(v2, labels, name)
            sizes[1].append(os.path.getsize(a_path))
            sizes[2].append(os.path.getsize(b_path))
            a, b = oc.read_exr_channels(a_path), oc.read_exr_channels(b_path)
            bad = [m for m in ["instance", "region", "depth", "obj.X", "obj.Y", "obj.Z"]
                   if a[m].view(np.uint32).tobytes() != b[m].view(np.uint32).tobytes()]
            if anchors is not None:
                obj = np.stack([b["obj.X"], b["obj.Y"], b["obj.Z"]], axis=-1)
                residual = np.zeros_like(obj)
                instances = gt[str(int(name.split(".")[0]))]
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
    for version in (1, 2):
        s = sizes[version]
        print("version %d: %d files, mean %.0f KB, median %.0f KB, largest %.0f KB" % (
            version, len(s), statistics.mean(s) / 1024, statistics.median(s) / 1024,
            max(s) / 1024))
    print("version 2 / version 1: %.3f of the bytes (%.2fx smaller)" % (
        sum(sizes[2]) / sum(sizes[1]), sum(sizes[1]) / sum(sizes[2])))
    checked = "every map, residuals derived from anchors.json" if anchors is not None else \
        "the stored maps (no anchors.json)"
    print("bit-identical (%s): %d of %d frames" % (checked, frames - differing, frames))
    return 1 if differing else 0


if __name__ == "__main__":
    sys.exit(main())
