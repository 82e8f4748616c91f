"""Shared helpers of the BOP-toolkit oracle checks (tests/oracle/README.md).

Every check is a script that exits 0 (pass), 77 (skip: the toolkit, a Python module or a binary is
missing; the reason is printed) or 1 (fail: the message names the file, the field, what was
expected and what was found). The toolkit is used where it lies (../shared/vendor/bop_toolkit),
through sys.path; nothing of it or of ../shared is copied into the project.
"""

import argparse
import importlib
import json
import os
import shutil
import struct
import subprocess
import sys
import tempfile
import time
import zlib

SKIP = 77
FAIL = 1


def skip(message):
    print("SKIP: " + message, flush=True)
    sys.exit(SKIP)


class CheckFailed(Exception):
    pass


class Failures:
    """Collects failures (file, field, expected, found) and prints them all at the end."""

    def __init__(self, limit=25):
        self.items = []
        self.limit = limit

    def add(self, where, field, expected, found):
        self.items.append((str(where), str(field), str(expected), str(found)))

    def check(self, ok, where, field, expected, found):
        if not ok:
            self.add(where, field, expected, found)
        return ok

    def report_and_exit(self, name, started):
        elapsed = time.time() - started
        if self.items:
            print("FAIL: %s: %d failure(s) (%.1f s)" % (name, len(self.items), elapsed))
            for where, field, expected, found in self.items[: self.limit]:
                print("  %s: %s: expected %s, found %s" % (where, field, expected, found))
            if len(self.items) > self.limit:
                print("  ... and %d more" % (len(self.items) - self.limit))
            sys.exit(FAIL)
        print("PASS: %s (%.1f s)" % (name, elapsed))
        sys.exit(0)


def parse_args(description, need_train=False):
    p = argparse.ArgumentParser(description=description)
    p.add_argument("--render", required=True, help="path of the rdpn-render binary")
    p.add_argument("--train", default="", help="path of the rdpn-train binary (checks 4, 5)")
    p.add_argument("--source", required=True, help="project source folder")
    p.add_argument("--shared", required=True, help="RDPN_SHARED_DIR (../shared)")
    p.add_argument("--work", default="", help="parent of the temporary folder (default: system temp)")
    p.add_argument("--keep", action="store_true", help="keep the temporary folder")
    p.add_argument("--scenes", type=int, default=0, help="scenes to render (0: the check's own)")
    p.add_argument("--views", type=int, default=0, help="views per scene (0: the check's own)")
    args = p.parse_args()
    if not os.path.isfile(args.render):
        skip("rdpn-render binary not found at " + args.render)
    if need_train and (not args.train or not os.path.isfile(args.train)):
        skip("rdpn-train is not built (no TARGET rdpn-train, or not at '%s')" % args.train)
    return args


def import_toolkit(shared_dir, renderer=False):
    """Imports the toolkit's library from SHARED/vendor/bop_toolkit (skips when absent)."""
    root = os.path.join(shared_dir, "vendor", "bop_toolkit")
    if not os.path.isfile(os.path.join(root, "bop_toolkit_lib", "inout.py")):
        skip("the BOP toolkit is not at %s (../shared/vendor/bop_toolkit)" % root)
    modules = ["numpy", "scipy", "imageio", "png", "PIL", "cv2"]
    if renderer:
        modules += ["vispy", "OpenGL"]
    for m in modules:
        try:
            importlib.import_module(m)
        except Exception as e:  # noqa: BLE001 (any import problem means skip)
            skip("Python module '%s' is missing for %s (%s): install the Debian package "
                 "python3-%s" % (m, sys.executable, e, {"PIL": "pil", "cv2": "opencv",
                                                       "OpenGL": "opengl"}.get(m, m.lower())))
    import imageio

    if "imageio.v2" not in sys.modules:
        try:
            importlib.import_module("imageio.v2")
        except Exception:  # noqa: BLE001 Debian's imageio 2.4 has no v2
            sys.modules["imageio.v2"] = imageio
    if renderer:
        os.environ.setdefault("EGL_PLATFORM", "surfaceless")
    if root not in sys.path:
        sys.path.insert(0, root)
    from bop_toolkit_lib import inout, misc, visibility  # noqa: F401

    return root


def toolkit_renderer(width, height, model_paths):
    """The toolkit's vispy renderer (depth mode) with the given {obj_id: ply path}."""
    import contextlib
    import io

    buf = io.StringIO()
    try:
        with contextlib.redirect_stdout(buf):
            from bop_toolkit_lib.rendering import renderer

            ren = renderer.create_renderer(width, height, "vispy", mode="depth")
            for obj_id, path in sorted(model_paths.items()):
                ren.add_object(obj_id, path)
    except Exception as e:  # noqa: BLE001 no EGL / no GL: skip, saying why
        skip("the toolkit's vispy renderer does not start headless (EGL_PLATFORM=%s): %s: %s"
             % (os.environ.get("EGL_PLATFORM"), type(e).__name__, e))
    return ren


class TempDir:
    def __init__(self, args, name):
        parent = args.work or None
        if parent:
            os.makedirs(parent, exist_ok=True)
        self.path = tempfile.mkdtemp(prefix="oracle-%s-" % name, dir=parent)
        self.keep = args.keep

    def __enter__(self):
        return self.path

    def __exit__(self, *exc):
        if self.keep:
            print("kept " + self.path)
        else:
            shutil.rmtree(self.path, ignore_errors=True)


def run(cmd, what, timeout=600):
    started = time.time()
    r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                       timeout=timeout)
    if r.returncode != 0:
        print("FAIL: %s exited with %d: %s\n%s" % (what, r.returncode, " ".join(cmd),
                                                   r.stdout[-4000:]))
        sys.exit(FAIL)
    print("  %s: %.1f s" % (what, time.time() - started), flush=True)
    return r.stdout


def help_text(binary, sub):
    r = subprocess.run([binary, sub, "--help"], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                       text=True)
    return r.stdout


def has_pixel_convention(binary, sub):
    return "--pixel-convention" in help_text(binary, sub)


# A recipe without depth noise (clean depth in depth/), few scenes and views, 1 spp, the
# project's own models: scenes/small.yaml shrunk. Distractors stay (they occlude, carry no GT).
RECIPE = """seed: {seed}
split: {split}
scenes: {scenes}
views: {views}
targets:
  models: {models}
  per_scene: [3, 5]
distractors:
  shapes_per_scene: [2, 4]
  shape_size_mm: [30, 90]
placement:
  mode: physics
  room: {{size_mm: 3000, wall_height_mm: 1500}}
  physics: {{drop_area_mm: 200, drop_height_mm: [50, 300], max_time_s: 3}}
camera:
  intrinsics: lmo
  image_size: [{width}, {height}]
  radius_mm: [{rmin}, {rmax}]
  elevation_deg: [15, 80]
  min_distance_mm: 200
render: {{spp: 1}}
sensor:
  depth: none
"""


def make_models(args, root):
    models = os.path.join(root, "src_models")
    run([args.render, "models", "--in", os.path.join(args.source, "assets"), "--symmetries",
         os.path.join(args.source, "assets", "symmetries.json"), "--out", models],
        "rdpn-render models")
    return models


def make_split(args, root, split="train_pbr", scenes=2, views=2, seed=3, width=320, height=240,
               radius=(350, 550), extra=(), models=None, data_name="data"):
    """Renders a small clean-depth split into ROOT/data; returns (dataset dir, split dir)."""
    scenes = args.scenes or scenes
    views = args.views or views
    if models is None:
        models = make_models(args, root)
    recipe = os.path.join(root, "recipe.yaml")
    with open(recipe, "w") as f:
        f.write(RECIPE.format(seed=seed, split=split, scenes=scenes, views=views, models=models,
                              width=width, height=height, rmin=radius[0], rmax=radius[1]))
    data = os.path.join(root, data_name)
    run([args.render, "scenes", "--recipe", recipe, "--out", data, "--threads", "2"] + list(extra),
        "rdpn-render scenes (%d scenes x %d views, %dx%d)" % (scenes, views, width, height))
    return data, os.path.join(data, split)


def scene_dirs(split_dir):
    return sorted(os.path.join(split_dir, d) for d in os.listdir(split_dir)
                  if len(d) == 6 and d.isdigit() and os.path.isdir(os.path.join(split_dir, d)))


def load_json(path):
    with open(path) as f:
        return json.load(f)


def model_paths(models_dir):
    info = load_json(os.path.join(models_dir, "models_info.json"))
    return {int(k): os.path.join(models_dir, "obj_%06d.ply" % int(k)) for k in info}


def load_mask(path):
    """A BOP mask PNG as a bool array (the toolkit's own loader)."""
    from bop_toolkit_lib import inout

    return inout.load_im(path) > 0


def percentiles(values, ps=(50, 90, 99, 100)):
    import numpy as np

    if len(values) == 0:
        return "n=0"
    a = np.asarray(values, dtype=float)
    return "n=%d mean=%.3g %s" % (a.size, a.mean(), " ".join(
        "p%d=%.3g" % (p, np.percentile(a, p)) for p in ps))


def histogram(values):
    """{value: count} of small integers, as text."""
    counts = {}
    for v in values:
        counts[int(v)] = counts.get(int(v), 0) + 1
    return "{" + ", ".join("%d: %d" % (k, counts[k]) for k in sorted(counts)) + "}"


# --- A minimal reader of the label EXR (scanline, NONE / ZIPS / ZIP compression) -------------

_EXR_TYPES = {0: ("I", 4), 1: ("e", 2), 2: ("f", 4)}  # UINT, HALF, FLOAT


def read_exr_channels(path):
    """{channel name: HxW numpy array} of a scanline OpenEXR file (no tiles, no multipart).

    HALF channels come as their raw uint16 bits. A compact label file's coded maps (M.dhi and
    M.dlo, README "The label file") are also decoded here, independently of the project's reader,
    into float32 maps named M: in versions 2 and 3 the running sum along each row of
    (dhi << 16 | dlo) mod 2^32 is the float's bit pattern; version 4's codes are zigzag-coded, and
    its object coordinates are the code plus the prediction from depth, camera and pose."""
    import numpy as np

    with open(path, "rb") as f:
        data = f.read()
    if struct.unpack_from("<I", data, 0)[0] != 20000630:
        raise CheckFailed("%s: not an OpenEXR file" % path)
    pos = 8
    header = {}
    while data[pos] != 0:
        end = data.index(b"\0", pos)
        name = data[pos:end].decode()
        pos = end + 1
        end = data.index(b"\0", pos)
        pos = end + 1
        size = struct.unpack_from("<i", data, pos)[0]
        pos += 4
        header[name] = data[pos:pos + size]
        pos += size
    pos += 1
    channels = []
    raw = header["channels"]
    p = 0
    while raw[p] != 0:
        end = raw.index(b"\0", p)
        name = raw[p:end].decode()
        ptype = struct.unpack_from("<i", raw, end + 1)[0]
        channels.append((name, ptype))
        p = end + 1 + 16
    compression = header["compression"][0]
    xmin, ymin, xmax, ymax = struct.unpack("<4i", header["dataWindow"])
    width, height = xmax - xmin + 1, ymax - ymin + 1
    lines = {0: 1, 2: 1, 3: 16}.get(compression)
    if lines is None:
        raise CheckFailed("%s: compression %d is not read by this test" % (path, compression))
    chunks = (height + lines - 1) // lines
    offsets = struct.unpack_from("<%dQ" % chunks, data, pos)
    dtypes = {0: "<u4", 1: "<u2", 2: "<f4"}
    out = {name: np.zeros((height, width), dtype=dtypes[t]) for name, t in channels}
    line_bytes = sum(_EXR_TYPES[t][1] for _, t in channels) * width
    for off in offsets:
        y, size = struct.unpack_from("<ii", data, off)
        block = data[off + 8:off + 8 + size]
        n_lines = min(lines, ymax + 1 - y)
        expected = n_lines * line_bytes
        if compression != 0 and size < expected:
            t = np.frombuffer(zlib.decompress(block), dtype=np.uint8).astype(np.int32)
            t = ((np.cumsum(t - 128) + 128) % 256).astype(np.uint8)  # undo the predictor
            half = (t.size + 1) // 2
            u = np.empty_like(t)
            u[0::2] = t[:half]
            u[1::2] = t[half:]
            block = u.tobytes()
        q = 0
        for line in range(n_lines):
            row = y - ymin + line
            for name, ptype in channels:
                nbytes = _EXR_TYPES[ptype][1]
                out[name][row] = np.frombuffer(block, dtype=dtypes[ptype], count=width, offset=q)
                q += nbytes * width
    version = struct.unpack("<i", header["rdpnLabelVersion"])[0] if "rdpnLabelVersion" in header else 1
    codes = {name[:-4]: (out[name].astype(np.uint32) << np.uint32(16)) | out[name[:-4] + ".dlo"]
             for name in out if name.endswith(".dhi")}
    if version < 4:
        for name, d in codes.items():
            out[name] = np.cumsum(d, axis=1, dtype=np.uint32).view(np.float32)
        return out
    # Version 4: zigzag codes; depth summed along rows; obj = code + the prediction from the depth,
    # the camera (rdpnCameraK) and the instance's pose (rdpnPose.<i>), in float64 in the order
    # of render/io/label_file.h's predict_object_coordinates, rounded to float32.
    def unzigzag(z):
        return (z >> np.uint32(1)) ^ (np.uint32(0) - (z & np.uint32(1)))
    out["depth"] = np.cumsum(unzigzag(codes["depth"]), axis=1, dtype=np.uint32).view(np.float32)
    K = np.array(struct.unpack("<9d", header["rdpnCameraK"])).reshape(3, 3)
    fx, cx, fy, cy = K[0, 0], K[0, 2], K[1, 1], K[1, 2]
    instance = out["instance"]
    v, u = np.nonzero(instance)
    z = out["depth"][v, u].astype(np.float64)
    x = (u.astype(np.float64) - cx) / fx * z
    y = (v.astype(np.float64) - cy) / fy * z
    predicted = np.zeros((3, u.size), dtype=np.float32)
    for i in np.unique(instance[v, u]):
        key = "rdpnPose.%d" % i
        if key not in header:
            raise CheckFailed("%s: instance %d has no header attribute %s" % (path, i, key))
        M = np.array(struct.unpack("<16d", header[key])).reshape(4, 4)
        R, t = M[:3, :3], M[:3, 3]
        sel = instance[v, u] == i
        qx, qy, qz = x[sel] - t[0], y[sel] - t[1], z[sel] - t[2]
        for k in range(3):
            predicted[k, sel] = (R[0, k] * qx + R[1, k] * qy + R[2, k] * qz).astype(np.float32)
    for k, axis in enumerate("XYZ"):
        bits = unzigzag(codes["obj." + axis])
        with np.errstate(over="ignore"):
            bits[v, u] += predicted[k].view(np.uint32)
        out["obj." + axis] = bits.view(np.float32)
    return out
