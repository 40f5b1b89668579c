#!/usr/bin/env python3
"""The paper's figure set the way a NumPy user would compute it: the
comparison of the README's "Performance" section.

The vectorised closed form of the paper's 3-PRR (r = 1, l = 2, R = 2 read as
the circumradius, so the rails are at distance d = R/2 = 1 from O; the
conventions of docs/model.md), kappa of Abar, B and Kbar in closed form
(the eigenvalues of the Gram matrix) on 360 uniform orientation samples per
point, no refinement, on 201 x 201
cells, working modes 1 and 2; then the six maps written as CSV (x, y, kappa,
theta_opt). It is biased low (no refinement at interval ends, where
kappa(Abar) peaks in a cusp) and is not a reference for the numbers, only
for the time. The grid is read from one of isoloci's map CSVs when given
(the same cell centres, so the maps can be compared), else it is the
bounding box of a coarse scan of the workspace.

It is written for speed, as a NumPy user who cares would write it: every
array is (points, orientation samples), one elementwise operation per term
of the closed form (no einsum, no stacked axes), the (x, y)-free factors
tabulated once per orientation sample, only the points reachable at some
sample computed, 2048 points at a time. It runs on one core (NumPy's
elementwise operations are single-threaded), or on two with
`--two-processes` (below). An earlier version, with
einsum over stacked (points, samples, legs, 2) arrays, gave the same maps
(to 1e-11) about four times slower.

Needs Python 3 and numpy (not a dependency of isoloci). Run, from the
repository's root:

    cargo run --release -- run benches/figure_set.toml --out /tmp/figure_set
    python3 benches/numpy_figure_set.py /tmp/numpy_figure_set /tmp/figure_set/abar_wm1.csv

With `--two-processes` after the arguments, the two working modes run in
two processes, on both cores.
"""
import os
import sys
import time

import numpy as np

R_CIRC, r, l = 2.0, 1.0, 2.0
d = R_CIRC / 2.0
# Rails i = 1, 2, 3: normal n_i at angle alpha_i = pi/2 + 2 pi (i-1)/3, rail
# point c_i = d n_i, rail direction e_i = E n_i (E the quarter turn); the
# platform points at radius r in the directions w_i = n_i.
alpha = np.pi / 2 + 2 * np.pi * np.arange(3) / 3
n = np.stack([np.cos(alpha), np.sin(alpha)], axis=1)
e = np.stack([-n[:, 1], n[:, 0]], axis=1)
c = d * n
L = np.sqrt(2.0) * r  # the characteristic length of the paper's design


def leg_tables(T):
    """Per leg i and orientation sample t, what does not depend on (x, y):
    r u_i.n_i, and the two factors of k_i = cross(l_i, p - b_i) = h_i P_i +
    m_i Q_i (with l_i = h_i n_i + m_i e_i and p - b_i = -r u_i)."""
    ux = np.cos(T[:, None] + alpha[None, :])  # (nt, 3)
    uy = np.sin(T[:, None] + alpha[None, :])
    run = r * (ux * n[:, 0] + uy * n[:, 1])
    Pk = r * (n[:, 1] * ux - n[:, 0] * uy)
    Qk = r * (e[:, 1] * ux - e[:, 0] * uy)
    return run.T.copy(), Pk.T.copy(), Qk.T.copy()  # (3, nt) each


def kappas(x, y, tables, signs):
    """kappa of Abar, B, Kbar at the points (x, y) (1-D arrays) and every
    orientation sample (columns); -1 where unreachable. Every array is
    (points, samples): one elementwise operation per term, no einsum, no
    stacked axes."""
    run, Pk, Qk = tables
    hs = [(x * n[i, 0] + y * n[i, 1] - d)[:, None] + run[i][None, :] for i in range(3)]
    ok = (np.abs(hs[0]) <= l) & (np.abs(hs[1]) <= l) & (np.abs(hs[2]) <= l)
    # Only the points reachable at some sample are computed.
    rows = ok.any(axis=1)
    full = [np.full(ok.shape, -1.0) for _ in range(3)]
    if not rows.any():
        return full
    ok = ok[rows]
    G = [0.0] * 6  # Gram matrix of Abar: 00, 01, 02, 11, 12, 22
    H = [0.0] * 6  # of Kbar (rows of Abar over m_i)
    am = []
    for i in range(3):
        h = hs[i][rows]
        mm = np.sqrt(np.maximum(l * l - h * h, 0.0))
        am.append(mm)
        m = signs[i] * mm
        a0 = h * n[i, 0] + m * e[i, 0]
        a1 = h * n[i, 1] + m * e[i, 1]
        a2 = (h * Pk[i][None, :] + m * Qk[i][None, :]) * (1.0 / L)
        terms = (a0 * a0, a0 * a1, a0 * a2, a1 * a1, a1 * a2, a2 * a2)
        # 1/m_i^2 is inf at a serial singularity (m_i = 0): Kbar's Gram
        # entries are then inf or NaN and its kappa 0, as in isoloci.
        with np.errstate(divide="ignore", invalid="ignore"):
            w = 1.0 / (mm * mm)
            for g in range(6):
                G[g] = G[g] + terms[g]
                H[g] = H[g] + terms[g] * w
    ka = kappa3(G)
    kb = np.minimum(np.minimum(am[0], am[1]), am[2])
    with np.errstate(divide="ignore", invalid="ignore"):
        kb = kb / np.maximum(np.maximum(am[0], am[1]), am[2])
    kk = kappa3(H)
    for f, v in zip(full, (ka, kb, kk)):
        f[rows] = np.where(ok, np.nan_to_num(v), -1.0)
    return full


def kappa3(G):
    """sigma_min / sigma_max of 3x3 matrices from their Gram matrices (the
    six entries G00, G01, G02, G11, G12, G22, arrays), in closed form: the
    eigenvalues of a symmetric 3x3 by the trigonometric formula (what a
    NumPy user writes for speed; np.linalg.svd is ~20 times slower here)."""
    g00, g01, g02, g11, g12, g22 = G
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        q = (g00 + g11 + g22) / 3
        b00, b11, b22 = g00 - q, g11 - q, g22 - q
        off = g01 * g01 + g02 * g02 + g12 * g12
        p = np.sqrt((b00 * b00 + b11 * b11 + b22 * b22 + 2 * off) / 6)
        det_b = b00 * (b11 * b22 - g12 * g12) - g01 * (g01 * b22 - g12 * g02) + g02 * (g01 * g12 - b11 * g02)
        rr = np.clip(np.nan_to_num(det_b / (2 * p * p * p)), -1, 1)
        phi = np.arccos(rr) / 3
        lmax = q + 2 * p * np.cos(phi)
        lmin = q + 2 * p * np.cos(phi + 2 * np.pi / 3)
        return np.sqrt(np.maximum(lmin, 0) / lmax)


def grid(like):
    if like:
        xy = np.loadtxt(like, delimiter=",", skiprows=1, usecols=(0, 1))
        xs, ys = np.unique(xy[:, 0]), np.unique(xy[:, 1])
        return xs, ys
    # The workspace's bounding box from a coarse scan, as cell centres.
    reach = d + l + r
    g = np.linspace(-reach, reach, 161)
    X, Y = np.meshgrid(g, g)
    tables = leg_tables(np.linspace(-np.pi, np.pi, 36, endpoint=False))
    ok = (kappas(X.ravel(), Y.ravel(), tables, (-1, -1, -1))[1].max(-1) >= 0).reshape(X.shape)
    x0, x1, y0, y1 = X[ok].min(), X[ok].max(), Y[ok].min(), Y[ok].max()
    h = (x1 - x0) / 201, (y1 - y0) / 201
    return x0 + (np.arange(201) + 0.5) * h[0], y0 + (np.arange(201) + 0.5) * h[1]


def maps(signs, xs, ys, nt=360, chunk=2048):
    T = np.linspace(-np.pi, np.pi, nt, endpoint=False)
    tables = leg_tables(T)
    X, Y = np.meshgrid(xs, ys)
    x, y = X.ravel(), Y.ravel()
    out = [(np.full(x.shape, np.nan), np.full(x.shape, np.nan)) for _ in range(3)]
    # chunk points at a time: the (chunk, nt) arrays stay in the cache.
    for j in range(0, len(x), chunk):
        ks = kappas(x[j : j + chunk], y[j : j + chunk], tables, signs)
        for (kap, th), v in zip(out, ks):
            best = v.argmax(-1)
            val = v[np.arange(len(best)), best]
            kap[j : j + chunk] = np.where(val >= 0, val, np.nan)
            th[j : j + chunk] = np.where(val >= 0, T[best], np.nan)
    return X, Y, [(k.reshape(X.shape), t.reshape(X.shape)) for k, t in out]


def mode_files(job):
    """One working mode's three maps, computed and written."""
    out, wm, signs, xs, ys = job
    X, Y, out_maps = maps(signs, xs, ys)
    for name, (kap, th) in zip(("abar", "b", "kbar"), out_maps):
        rows = np.stack([X.ravel(), Y.ravel(), kap.ravel(), th.ravel()], axis=1)
        np.savetxt(os.path.join(out, f"{name}_wm{wm}.csv"), rows, delimiter=",", header="x,y,kappa,theta_opt", comments="", fmt="%.17g")


def main():
    args = [a for a in sys.argv[1:] if a != "--two-processes"]
    out = args[0] if len(args) > 0 else "numpy_figure_set"
    like = args[1] if len(args) > 1 else None
    os.makedirs(out, exist_ok=True)
    xs, ys = grid(like)
    t0 = time.perf_counter()
    # Working modes 1 and 2 of docs/model.md: signs (-,-,-) and (+,-,-).
    jobs = [(out, 1, (-1, -1, -1), xs, ys), (out, 2, (1, -1, -1), xs, ys)]
    if "--two-processes" in sys.argv:
        # One process per working mode: both cores, as isoloci uses them.
        from multiprocessing import Pool

        with Pool(2) as pool:
            pool.map(mode_files, jobs)
    else:
        for job in jobs:
            mode_files(job)
    print(f"numpy figure set: {time.perf_counter() - t0:.2f} s")


if __name__ == "__main__":
    main()
