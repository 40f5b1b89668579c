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

Needs Python 3 and numpy (not a dependency of isoloci). Run, from the
repository's root:

    cargo run --release -- run benches/figure_set.toml --out /tmp/figure_set
    python3 benches/numpy_figure_set.py /tmp/numpy_figure_set /tmp/figure_set/abar_wm1.csv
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


def kappas(X, Y, T, signs):
    """kappa of Abar, B, Kbar at every (x, y) of X, Y and theta of T; -1
    where unreachable."""
    P = np.stack([X, Y], axis=-1)[..., None, None, :]  # (..., 1, 1, 2)
    u = np.stack([np.cos(T[:, None] + alpha[None, :]), np.sin(T[:, None] + alpha[None, :])], axis=-1)  # (nt, 3, 2)
    B = P + r * u  # (..., nt, 3, 2)
    rel = B - c
    h = np.einsum("...ij,ij->...i", rel, n)
    ok = np.all(np.abs(h) <= l, axis=-1)
    m = np.asarray(signs, dtype=float) * np.sqrt(np.clip(l * l - h * h, 0, None))
    lv = h[..., None] * n + m[..., None] * e  # leg vectors l_i = h n + m e
    q = P - B  # p - b_i
    k = lv[..., 0] * q[..., 1] - lv[..., 1] * q[..., 0]  # cross(l_i, p - b_i)
    A = np.concatenate([lv, (k / L)[..., None]], axis=-1)  # rows of Abar
    ka = kappa3(A)
    am = np.abs(m)
    kb = am.min(-1) / np.maximum(am.max(-1), 1e-300)
    with np.errstate(divide="ignore", invalid="ignore"):
        K = np.nan_to_num(A / m[..., None])
    kk = kappa3(K)
    return [np.where(ok, v, -1.0) for v in (ka, kb, kk)]


def kappa3(M):
    """sigma_min / sigma_max of 3x3 matrices (last two axes), in closed
    form: the eigenvalues of M^T M by the trigonometric formula (what a
    NumPy user writes for speed; np.linalg.svd is ~20 times slower here)."""
    G = np.einsum("...ki,...kj->...ij", M, M)
    q = (G[..., 0, 0] + G[..., 1, 1] + G[..., 2, 2]) / 3
    off = G[..., 0, 1] ** 2 + G[..., 0, 2] ** 2 + G[..., 1, 2] ** 2
    b00, b11, b22 = G[..., 0, 0] - q, G[..., 1, 1] - q, G[..., 2, 2] - q
    p = np.sqrt((b00**2 + b11**2 + b22**2 + 2 * off) / 6)
    det_b = (
        b00 * (b11 * b22 - G[..., 1, 2] ** 2)
        - G[..., 0, 1] * (G[..., 0, 1] * b22 - G[..., 1, 2] * G[..., 0, 2])
        + G[..., 0, 2] * (G[..., 0, 1] * G[..., 1, 2] - b11 * G[..., 0, 2])
    )
    with np.errstate(divide="ignore", invalid="ignore"):
        rr = np.clip(np.nan_to_num(det_b / (2 * p**3)), -1, 1)
    phi = np.arccos(rr) / 3
    lmax = q + 2 * p * np.cos(phi)
    lmin = q + 2 * p * np.cos(phi + 2 * np.pi / 3)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.nan_to_num(np.sqrt(np.clip(lmin, 0, None) / lmax))


def grid(like):
    if like:
        xy = np.loadtxt(like, delimiter=",", skiprows=1, usecols=(0, 1))
        xs, ys = np.unique(xy[:, 0]), np.unique(xy[:, 1])
        return xs, ys
    # The workspace's bounding box from a coarse scan, as cell centres.
    reach = d + l + r
    g = np.linspace(-reach, reach, 161)
    X, Y = np.meshgrid(g, g)
    ok = kappas(X, Y, np.linspace(-np.pi, np.pi, 36, endpoint=False), (-1, -1, -1))[1].max(-1) >= 0
    x0, x1, y0, y1 = X[ok].min(), X[ok].max(), Y[ok].min(), Y[ok].max()
    h = (x1 - x0) / 201, (y1 - y0) / 201
    return x0 + (np.arange(201) + 0.5) * h[0], y0 + (np.arange(201) + 0.5) * h[1]


def maps(signs, xs, ys, nt=360, rows=8):
    T = np.linspace(-np.pi, np.pi, nt, endpoint=False)
    X, Y = np.meshgrid(xs, ys)
    out = [(np.full(X.shape, np.nan), np.full(X.shape, np.nan)) for _ in range(3)]
    # A few grid rows at a time: the (rows, nx, nt, 3, 3) arrays stay small.
    for j in range(0, len(ys), rows):
        ks = kappas(X[j : j + rows], Y[j : j + rows], T, signs)
        for (kap, th), v in zip(out, ks):
            best = v.argmax(-1)
            val = np.take_along_axis(v, best[..., None], -1)[..., 0]
            kap[j : j + rows] = np.where(val >= 0, val, np.nan)
            th[j : j + rows] = np.where(val >= 0, T[best], np.nan)
    return X, Y, out


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else "numpy_figure_set"
    like = sys.argv[2] if len(sys.argv) > 2 else None
    os.makedirs(out, exist_ok=True)
    xs, ys = grid(like)
    t0 = time.perf_counter()
    # Working modes 1 and 2 of docs/model.md: signs (-,-,-) and (+,-,-).
    for wm, signs in ((1, (-1, -1, -1)), (2, (1, -1, -1))):
        X, Y, out_maps = maps(signs, xs, ys)
        for name, (kap, th) in zip(("abar", "b", "kbar"), out_maps):
            rows = np.stack([X.ravel(), Y.ravel(), kap.ravel(), th.ravel()], axis=1)
            np.savetxt(os.path.join(out, f"{name}_wm{wm}.csv"), rows, delimiter=",", header="x,y,kappa,theta_opt", comments="", fmt="%.17g")
    print(f"numpy figure set: {time.perf_counter() - t0:.2f} s")


if __name__ == "__main__":
    main()
