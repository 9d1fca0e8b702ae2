#!/usr/bin/env python3
"""Measuring instrument (not used by tests or CI): writes the GrabCut iteration-1
and iteration-2 graphs of `../shared/peers/maxflow/dyn_grabcut.py` as DIMACS files,
so `grasp maxflow ITER1 --then ITER2` can time our tree reuse on exactly the
graphs PyMaxflow's reuse is timed on.

    PY=$(bash ../shared/peers/setup.sh | tail -n 1)
    $PY benches/peers/dyn_grabcut_export.py OUTDIR [--only gc_coffee_600,...]

Writes OUTDIR/NAME.iter1.max and OUTDIR/NAME.iter2.max (t-links normalised per
node as gen_graphs.py does, so each file's flow differs from the energy by a
constant; both files have the same n-links).
"""
import argparse
import os
import sys

import numpy as np

PEERS = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "..", "shared", "peers", "maxflow")
sys.path.insert(0, os.path.abspath(PEERS))
import dyn_grabcut as dg  # noqa: E402
import gen_graphs as gg  # noqa: E402


def export(name, outdir, scale=100.0, gamma=50.0, kcomp=5, seed=0):
    import maxflow
    spec = gg.INSTANCES[name]
    img = gg.load_image(spec["image"], spec["upscale"]).astype(np.float64)
    (h, w), _, _, nlinks, meta = gg.grabcut_graph(spec, scale, seed, gamma, kcomp)
    x0, y0, x1, y1 = meta["box_xyxy"]
    inside = np.zeros((h, w), bool)
    inside[y0:y1, x0:x1] = True
    z = img.reshape(-1, 3)
    box = inside.ravel()
    bg, fg = gg.GMM(kcomp), gg.GMM(kcomp)
    bgx, fgx = z[~box], z[box]
    bg.learn(bgx, gg.kmeans_labels(bgx, kcomp, seed))
    fg.learn(fgx, gg.kmeans_labels(fgx, kcomp, seed + 1))
    bg.learn(bgx, bg.which(bgx))
    fg.learn(fgx, fg.which(fgx))
    lam = 9.0 * gamma
    src1, snk1 = dg.iteration_tlinks(img, inside, None, bg, fg, scale, lam, False)
    ei = np.concatenate([p for p, _, _, _ in nlinks])
    ej = np.concatenate([q for _, q, _, _ in nlinks])
    ec = np.concatenate([c for _, _, c, _ in nlinks])
    g1, ids = dg.build(h * w, src1, snk1, ei, ej, ec)
    g1.maxflow()
    seg_fg = ~g1.get_grid_segments(ids)
    src2, snk2 = dg.iteration_tlinks(img, inside, seg_fg, bg, fg, scale, lam, True)
    for tag, (s, t) in (("iter1", (src1, snk1)), ("iter2", (src2, snk2))):
        s_n, t_n, const = gg.normalise_tlinks(s, t)
        path = os.path.join(outdir, "%s.%s.max" % (name, tag))
        gg.write_dimacs(path, h * w, s_n, t_n, nlinks,
                        ["%s %s from dyn_grabcut_export.py" % (name, tag),
                         "grid shape %dx%d; tlinks normalised; energy = flow + %d" % (h, w, const)])
        print(path, flush=True)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("outdir")
    ap.add_argument("--only", default="gc_coffee_600,gc_astronaut_512,gc_astronaut_1024,gc_coffee_1500")
    a = ap.parse_args()
    os.makedirs(a.outdir, exist_ok=True)
    for name in a.only.split(","):
        export(name, a.outdir)


if __name__ == "__main__":
    main()
