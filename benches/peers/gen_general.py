#!/usr/bin/env python3
"""General (non-grid) max-flow graphs as DIMACS files, for `bench_peers.py`.

    python gen_general.py OUTDIR

Writes the four graphs of the push-relabel comparison (session note of
2026-12-18): GENRMF frames (Goldberg's generator: a x a frames, b of them,
in-frame capacity c2 * a^2, random arcs between frames with
capacities c1..c2), a random sparse graph with t-links, and a 6-nearest-
neighbour graph of random 2-D points with smooth t-links (superpixel-like).
The first three are drawn one after the other from one generator seeded 7;
the wide GENRMF graph from a fresh generator seeded 7 (as they were made).
A measuring instrument only: nothing in the project depends on it.
"""
import os
import sys

import numpy as np


def write(path, n, s, t, arcs):
    with open(path, "w") as f:
        f.write("c %s\np max %d %d\nn %d s\nn %d t\n" % (os.path.basename(path), n, len(arcs), s, t))
        np.savetxt(f, arcs, fmt="a %d %d %d")


def genrmf(rng, a, b, c1, c2):
    """GENRMF-like: b frames of a x a nodes, capacity c2 * a^2 both ways within
    a frame, one arc per node to a random node of the next frame (c1..c2)."""
    n = a * a * b
    arcs = []
    idx = np.arange(n).reshape(b, a, a) + 1
    big = c2 * a * a
    for k in range(b):
        fr = idx[k]
        for (p, q) in [(fr[:, :-1], fr[:, 1:]), (fr[:-1, :], fr[1:, :])]:
            p, q = p.ravel(), q.ravel()
            arcs.append(np.stack([p, q, np.full(p.size, big)], 1)); arcs.append(np.stack([q, p, np.full(p.size, big)], 1))
        if k + 1 < b:
            perm = rng.permutation(a * a)
            p = fr.ravel(); q = idx[k + 1].ravel()[perm]
            arcs.append(np.stack([p, q, rng.integers(c1, c2 + 1, p.size)], 1))
    return n, 1, n, np.concatenate(arcs)


def rand_sparse(rng, n, m, frac):
    """n nodes, m random arcs (1..999), a fraction frac of the nodes linked to
    the source and as many to the sink (1..4999)."""
    s, t = n + 1, n + 2
    u = rng.integers(1, n + 1, m); v = rng.integers(1, n + 1, m); keep = u != v
    arcs = [np.stack([u[keep], v[keep], rng.integers(1, 1000, keep.sum())], 1)]
    src = rng.choice(n, int(n * frac), replace=False) + 1; snk = rng.choice(n, int(n * frac), replace=False) + 1
    arcs.append(np.stack([np.full(src.size, s), src, rng.integers(1, 5000, src.size)], 1))
    arcs.append(np.stack([snk, np.full(snk.size, t), rng.integers(1, 5000, snk.size)], 1))
    return n + 2, s, t, np.concatenate(arcs)


def knn(rng, n, k):
    """The k nearest neighbours of n random points in the unit square, both
    ways, capacity falling with distance; t-links from a smooth noisy field."""
    from scipy.spatial import cKDTree
    pts = rng.random((n, 2))
    tr = cKDTree(pts); d, nb = tr.query(pts, k + 1)
    u = np.repeat(np.arange(n), k) + 1; v = nb[:, 1:].ravel() + 1
    w = np.rint(1000 * np.exp(-(d[:, 1:].ravel() * np.sqrt(n)) ** 2)).astype(np.int64) + 1
    arcs = [np.stack([u, v, w], 1), np.stack([v, u, w], 1)]
    field = np.sin(6 * pts[:, 0]) * np.cos(5 * pts[:, 1]) + 0.3 * rng.standard_normal(n)
    s, t = n + 1, n + 2
    fs = np.rint(np.maximum(field, 0) * 3000).astype(np.int64); ft = np.rint(np.maximum(-field, 0) * 3000).astype(np.int64)
    i = np.nonzero(fs)[0]; arcs.append(np.stack([np.full(i.size, s), i + 1, fs[i]], 1))
    i = np.nonzero(ft)[0]; arcs.append(np.stack([i + 1, np.full(i.size, t), ft[i]], 1))
    return n + 2, s, t, np.concatenate(arcs)


def main():
    out = sys.argv[1]
    os.makedirs(out, exist_ok=True)
    rng = np.random.default_rng(7)
    plan = [("genrmf_32x32x64", lambda r: genrmf(r, 32, 64, 1, 10000), rng),
            ("rand_200k_1M", lambda r: rand_sparse(r, 200000, 1000000, 0.1), rng),
            ("knn_300k_k6", lambda r: knn(r, 300000, 6), rng),
            ("genrmf_wide_64x64x16", lambda r: genrmf(r, 64, 16, 1, 10000), np.random.default_rng(7))]
    for name, make, r in plan:
        n, s, t, arcs = make(r)
        write(os.path.join(out, name + ".max"), n, s, t, arcs)
        print(name, n, len(arcs), flush=True)


if __name__ == "__main__":
    main()
