#!/usr/bin/python3
"""The comparison of scripts/bench_vs_cycles.sh: every image's RMSE against its own renderer's
reference (8-bit display values, all pixels and channels) and relative to that reference's mean
level (the renderers' tone curves differ, so noise is compared relative to brightness), then,
for each family of rdpn-render settings (direct light; one bounce), the fastest setting whose
relative RMSE is at most Cycles' and its speed-up. Writes OUT/vs_cycles.png: Cycles at
BlenderProc's settings and that rdpn-render image side by side, their references below.

  compare_vs_cycles.py OUT_DIR   (reads rdpn.json, cycles.json and the PNGs beside them)
"""
import json
import sys
from pathlib import Path

import cv2
import numpy as np


def load(path):
    image = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if image is None:
        sys.exit(f"compare_vs_cycles: cannot read {path}")
    return image.astype(np.float64)


def rmse(image, reference):
    return float(np.sqrt(np.mean((image - reference) ** 2)))


out = Path(sys.argv[1])
rdpn = json.loads((out / "rdpn.json").read_text())
cycles = json.loads((out / "cycles.json").read_text())
cycles_ref = load(out / "cycles_ref.png")
cycles_img = load(out / "cycles.png")
c_rmse = rmse(cycles_img, cycles_ref)
c_rel = c_rmse / cycles_ref.mean()
print(f"Cycles {cycles['samples']} spp, adaptive {cycles['adaptive']}, 3 bounces, "
      f"{cycles['threads']} threads: {cycles['seconds']:.2f} s, RMSE {c_rmse:.3f} "
      f"(relative {c_rel:.4f}; its {cycles['ref_samples']} spp reference's mean level "
      f"{cycles_ref.mean():.1f})")
print(f"{'rdpn setting':<18} {'spp':>4} {'adaptive':>8} {'bounce':>6} {'seconds':>8} "
      f"{'RMSE':>7} {'relative':>9} {'Cycles / this':>13}")
rows = []
refs = {}
for s in rdpn["settings"]:
    if s["reference"] not in refs:
        refs[s["reference"]] = load(out / s["reference"])
    ref = refs[s["reference"]]
    image = load(out / f"rdpn_{s['name']}.png")
    e = rmse(image, ref)
    rel = e / ref.mean()
    rows.append((s, e, rel))
    print(f"{s['name']:<18} {s['spp']:>4} {s['adaptive']:>8.3f} {str(s['bounce']):>6} "
          f"{s['seconds']:>8.3f} {e:>7.3f} {rel:>9.4f} {cycles['seconds'] / s['seconds']:>12.1f}x")
chosen = None
for bounce in (False, True):
    family = [r for r in rows if r[0]["bounce"] == bounce and r[2] <= c_rel]
    label = "one bounce" if bounce else "direct light"
    if not family:
        print(f"{label}: no rdpn-render setting reaches Cycles' relative RMSE {c_rel:.4f}")
        continue
    best = min(family, key=lambda r: r[0]["seconds"])
    ratio = cycles["seconds"] / best[0]["seconds"]
    print(f"{label}: at equal or lower noise (relative RMSE {best[2]:.4f} <= {c_rel:.4f}) "
          f"rdpn-render {best[0]['name']} takes {best[0]['seconds']:.3f} s: {ratio:.1f}x faster "
          f"than Cycles")
    if bounce or chosen is None:
        chosen = best
if chosen is not None:
    top = np.hstack([cycles_img, load(out / f"rdpn_{chosen[0]['name']}.png")])
    bottom = np.hstack([cycles_ref, refs[chosen[0]["reference"]]])
    cv2.imwrite(str(out / "vs_cycles.png"), np.vstack([top, bottom]).astype(np.uint8))
    print(f"side by side (Cycles | rdpn-render {chosen[0]['name']}; references below): "
          f"{out / 'vs_cycles.png'}")
