#!/usr/bin/env python3
"""Measuring instrument (not used by tests or CI): checks `grasp threshold` on
whole colour images against the paper's rule (Eq. 9-11, real T, g <= T below)
computed in numpy on OpenCV's grey image, and times OpenCV's cvtColor +
threshold + moments chain on the benchmark's image sizes.

    PY=$(bash ../shared/peers/setup.sh | tail -n 1)
    $PY benches/peers/threshold_images.py --grasp target/release/grasp ../shared/data/*/images/*
    $PY benches/peers/threshold_images.py --timing      # OpenCV chain, 640x480 and 1920x1080

Prints one line per image (|dT|, centroid distance, foreground count match) and a
summary line in JSON.
"""
import argparse
import json
import subprocess
import sys
import time

import cv2
import numpy as np


def paper(g):
    g = g.ravel().astype(np.float64)
    lo_, hi_ = g.min(), g.max()
    t = (lo_ + hi_) / 2.0
    if lo_ == hi_:
        return t, 0
    it = 0
    while True:
        it += 1
        lo = g <= t
        nt = (g[lo].mean() + g[~lo].mean()) / 2.0
        if nt == t:
            return t, it
        t = nt


def segmented_scene(w, h, seed):
    """Same shape of input as benches/src/lib.rs (black background, textured ellipse)."""
    rng = np.random.default_rng(seed)
    v, u = np.mgrid[0:h, 0:w]
    inside = ((u - 0.55 * w) / (0.28 * w)) ** 2 + ((v - 0.45 * h) / (0.3 * h)) ** 2 <= 1.0
    stripe = np.where(((u // 16 + v // 16) % 2) == 0, 60, 0)
    n = rng.integers(0, 64, (h, w, 3))
    rgb = np.stack([120 + n[..., 0] + stripe, 90 + n[..., 1], 60 + n[..., 2] + stripe // 2], -1)
    rgb[~inside] = 0
    return np.ascontiguousarray(rgb[..., ::-1].astype(np.uint8))  # BGR for OpenCV


def timing():
    cv2.setNumThreads(1)
    out = {}
    for w, h in ((640, 480), (1920, 1080)):
        bgr = segmented_scene(w, h, 7)
        def chain():
            g = cv2.cvtColor(bgr, cv2.COLOR_BGR2GRAY)
            t, _ = cv2.threshold(g, 0, 255, cv2.THRESH_BINARY | cv2.THRESH_OTSU)
            _, b = cv2.threshold(g, t, 255, cv2.THRESH_BINARY)
            m = cv2.moments(b, True)
            return m["m10"] / max(m["m00"], 1)
        for _ in range(20):
            chain()
        ts = []
        for _ in range(200):
            t0 = time.perf_counter()
            chain()
            ts.append(time.perf_counter() - t0)
        out["%dx%d" % (w, h)] = dict(median_ms=1e3 * float(np.median(ts)), min_ms=1e3 * float(np.min(ts)))
        print("opencv cvtColor+threshold(otsu)+threshold+moments %dx%d: median %.3f ms, min %.3f ms (1 thread)"
              % (w, h, out["%dx%d" % (w, h)]["median_ms"], out["%dx%d" % (w, h)]["min_ms"]))
    print(json.dumps(out))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("images", nargs="*")
    ap.add_argument("--grasp", default="target/release/grasp")
    ap.add_argument("--timing", action="store_true")
    ap.add_argument("--via-png", action="store_true",
                    help="hand ours OpenCV's decoded pixels as a PNG, so JPEG decoder differences drop out")
    a = ap.parse_args()
    if a.timing:
        timing()
        return
    worst_dt, worst_c, mismatched, n = 0.0, 0.0, 0, 0
    for path in a.images:
        bgr = cv2.imread(path, cv2.IMREAD_COLOR)
        if bgr is None:
            continue
        g = cv2.cvtColor(bgr, cv2.COLOR_BGR2GRAY)
        t, it = paper(g)
        b = g > t
        vs, us = np.nonzero(b)
        ref_c = (us.mean(), vs.mean()) if us.size else None
        arg = path
        if a.via_png:
            import os
            import tempfile
            arg = os.path.join(tempfile.gettempdir(), "threshold_images_%d.png" % os.getpid())
            cv2.imwrite(arg, bgr)
        p = subprocess.run([a.grasp, "threshold", "--image", arg], capture_output=True, text=True)
        if p.returncode != 0:
            print("FAIL", path, p.stderr.strip())
            mismatched += 1
            continue
        o = json.loads(p.stdout.strip().splitlines()[-1])
        dt = abs(o["threshold"] - t)
        dc = 0.0 if ref_c is None and o["centroid"] is None else float(np.hypot(o["centroid"][0] - ref_c[0], o["centroid"][1] - ref_c[1]))
        same_n = o["foreground_pixels"] == int(b.sum())
        mismatched += (not same_n) or dt > 1.0 or dc > 0.5
        worst_dt, worst_c, n = max(worst_dt, dt), max(worst_c, dc), n + 1
        print("%-60s T_ref %9.4f it %2d  |dT| %.2e  |dc| %.2e px  fg %s" % (path[-60:], t, it, dt, dc, "same" if same_n else "DIFFERENT"))
    print(json.dumps(dict(images=n, max_abs_dT=worst_dt, max_centroid_px=worst_c, out_of_tolerance=mismatched)))
    sys.exit(1 if mismatched else 0)


if __name__ == "__main__":
    main()
