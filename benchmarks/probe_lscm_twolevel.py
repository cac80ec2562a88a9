"""Probe (issue 23, round 7): LSCM's pinned system on the 30 x 8 m facade solved by a two-level
deflated PCG whose fine-level preconditioner is ONE Cholesky factor of the pinned cotangent
Laplacian (shared by u and v) and whose coarse space is bilinear interpolation from a regular
grid over the best-fit-plane projection; against CHOLMOD on the whole (2V, 2V) system.

    python benchmarks/probe_lscm_twolevel.py VERTICES COARSE_RATIO TOL
"""

from __future__ import annotations

import resource
import sys
import time
from pathlib import Path

import numpy as np

sys.path[:0] = [str(Path(__file__).parent), str(Path(__file__).parents[1])]


def rss() -> float:
    with open("/proc/self/status") as fh:
        for line in fh:
            if line.startswith("VmRSS"):
                return int(line.split()[1]) / 1024
    return 0.0


def main(n: int, ratio: float, tol: float, direct: bool = True) -> None:
    from bench_cloud_big import facade_mesh_ply

    from ssk_cli.surface import unwrap as U
    from ssk_cli.surface.ply import read_simple_ply

    columns = int(round(np.sqrt(n * 30 / 8)))
    v, f = read_simple_ply(facade_mesh_ply(columns, int(round(n / columns))))
    v, f = np.asarray(v, float), np.asarray(f, np.int64)
    v = v - 0.5 * (v.min(axis=0) + v.max(axis=0))
    surface = type("S", (), {"vertices": v, "faces": f})()
    boundary, edges = U._check_disk(surface)
    n = len(v)
    ref = None
    if direct:
        t = time.process_time()
        r0 = rss()
        ref = U._lscm(v, f, boundary, edges)
        print(f"direct CHOLMOD {time.process_time() - t:.1f} CPU s (rss before {r0:.0f} MiB)", flush=True)
    t = time.process_time()
    x, info = _lscm_twolevel(v, f, boundary, edges, ratio=ratio, tol=tol, verbose=True, band=BAND)
    print(f"two-level {time.process_time() - t:.1f} CPU s, {info}; peak rss "
          f"{resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} MiB", flush=True)
    if ref is not None:
        print(f"max |dUV| vs direct: {np.abs(x - ref).max() * 1000:.4f} mm", flush=True)


def lscm_parts(vertices: np.ndarray, faces: np.ndarray, boundary_edges: np.ndarray):
    """(laplacian lower triplets (rows, cols, values), boundary half-edges i, j)."""
    from ssk_cli.surface import unwrap as U

    n = len(vertices)
    lo, hi, edge_weight, diagonal = U.cotangent_edges(vertices, faces)
    every = np.arange(n, dtype=np.int64)
    return (np.concatenate([hi, every]), np.concatenate([lo, every]), np.concatenate([-edge_weight, diagonal]))


def _lscm_twolevel(vertices, faces, boundary, boundary_edges, *, ratio=64.0, tol=1e-10, max_steps=300, band=0,
                   verbose=False):
    import cvxopt
    import cvxopt.cholmod
    from scipy import sparse

    from ssk_cli.surface import unwrap as U

    t0 = time_cpu()
    n = len(vertices)
    pins = U._far_apart_pins(vertices, boundary)
    span = float(np.linalg.norm(vertices[pins[1]] - vertices[pins[0]]))
    rows, cols, values = lscm_parts(vertices, faces, boundary_edges)
    free = np.ones(n, dtype=bool)
    free[pins] = False
    index = np.cumsum(free) - 1
    m = n - 2
    # right-hand side, u part: -span * L[free, p1]; v part: -span * P[free, p1]
    b_u = np.zeros(n)
    at = cols == pins[1]
    np.add.at(b_u, rows[at], -span * values[at])
    at = (rows == pins[1]) & (cols != pins[1])
    np.add.at(b_u, cols[at], -span * values[at])
    i, j = boundary_edges[:, 0], boundary_edges[:, 1]
    # P[i, j] += 1/2, P[j, i] -= 1/2 (Q's v-rows, u-columns block)
    p_full = sparse.coo_matrix((np.r_[np.full(len(i), 0.5), np.full(len(i), -0.5)], (np.r_[i, j], np.r_[j, i])),
                               shape=(n, n)).tocsc()
    b_v = -span * p_full[:, pins[1]].toarray().ravel()
    p_f = p_full[free][:, free].tocsr()
    del p_full
    keep = free[rows] & free[cols]
    rows, cols, values = index[rows[keep]], index[cols[keep]], values[keep]
    lower = cvxopt.spmatrix(values, rows.astype(np.int64), cols.astype(np.int64), size=(m, m))
    off = rows != cols
    lap = sparse.csr_matrix((np.r_[values, values[off]], (np.r_[rows, cols[off]], np.r_[cols, rows[off]])),
                            shape=(m, m))
    del rows, cols, values, off, keep
    b = np.concatenate([b_u[free], b_v[free]])
    t1 = time_cpu()
    factor = cvxopt.cholmod.symbolic(lower)
    t2 = time_cpu()
    cvxopt.cholmod.numeric(lower, factor)
    del lower
    t3 = time_cpu()
    p_t = p_f.T.tocsr()

    def apply_q(x):
        xu, xv = x[:m], x[m:]
        return np.concatenate([lap @ xu + p_t @ xv, p_f @ xu + lap @ xv])

    def apply_m(r):
        rhs = cvxopt.matrix(np.ascontiguousarray(r.reshape(2, m).T))
        cvxopt.cholmod.solve(factor, rhs)
        return np.asarray(rhs).T.ravel()

    # coarse space: bilinear from a grid over the best-fit-plane projection
    centred = vertices - vertices.mean(axis=0)
    axes = np.linalg.svd(centred[:: max(1, n // 100_000)], full_matrices=False)[2]
    s, t = centred @ axes[0], centred @ axes[1]
    area = float(np.sum(U.face_areas(vertices, faces)))
    h = np.sqrt(area / n)
    step = h * np.sqrt(ratio)
    gs, gt = (s - s.min()) / step, (t - t.min()) / step
    nx, ny = int(gs.max()) + 2, int(gt.max()) + 2
    cs, ct = np.minimum(gs.astype(np.int64), nx - 2), np.minimum(gt.astype(np.int64), ny - 2)
    fs, ft = gs - cs, gt - ct
    node = cs * ny + ct
    vid = np.arange(n)
    interp = sparse.coo_matrix((np.r_[(1 - fs) * (1 - ft), fs * (1 - ft), (1 - fs) * ft, fs * ft],
                                (np.r_[vid, vid, vid, vid], np.r_[node, node + ny, node + 1, node + ny + 1])),
                               shape=(n, nx * ny)).tocsr()[free]
    if band:
        from scipy.sparse.csgraph import dijkstra

        adjacency = (lap != 0).astype(float)
        bfree = index[boundary[free[boundary]]]
        depth = dijkstra(adjacency, indices=bfree, min_only=True, limit=band, unweighted=True)
        inband = np.isfinite(depth)
        interp = sparse.diags((~inband).astype(float)) @ interp
    used = np.asarray(interp.sum(axis=0)).ravel() > 1e-3
    interp = interp[:, used].tocsc()
    if band:
        cols_band = np.flatnonzero(inband)
        eye = sparse.csc_matrix((np.ones(len(cols_band)), (cols_band, np.arange(len(cols_band)))),
                                shape=(m, len(cols_band)))
        interp = sparse.hstack([eye, interp]).tocsc()
    nc = interp.shape[1]
    li, pi = (lap @ interp), (p_f @ interp)
    pti = p_t @ interp
    qz = sparse.bmat([[li, pti], [pi, li]]).tocsc()
    z = sparse.block_diag([interp, interp]).tocsc()
    coarse = (z.T @ qz).tocoo()
    low = coarse.row >= coarse.col
    cmat = cvxopt.spmatrix(coarse.data[low], coarse.row[low].astype(np.int64), coarse.col[low].astype(np.int64),
                           size=(2 * nc, 2 * nc))
    cfactor = cvxopt.cholmod.symbolic(cmat)
    cvxopt.cholmod.numeric(cmat, cfactor)

    def coarse_solve(r):
        rhs = cvxopt.matrix(np.ascontiguousarray(z.T @ r))
        cvxopt.cholmod.solve(cfactor, rhs)
        return np.asarray(rhs).ravel()

    t4 = time_cpu()
    x = z @ coarse_solve(b)
    r = b - apply_q(x)
    bn = np.linalg.norm(b)

    def precondition(r):
        y = apply_m(r)
        return y - z @ coarse_solve(apply_q(y))

    zr = precondition(r)
    p = zr.copy()
    rz = r @ zr
    steps = 0
    for steps in range(1, max_steps + 1):
        q = apply_q(p)
        alpha = rz / (p @ q)
        x += alpha * p
        r -= alpha * q
        res = np.linalg.norm(r) / bn
        if verbose:
            print(f"  step {steps}: residual {res:.2e} |dx| {abs(alpha) * np.abs(p).max():.2e}", flush=True)
        if res < tol:
            break
        zr = precondition(r)
        rz, rz_old = r @ zr, rz
        p = zr + (rz / rz_old) * p
    t5 = time_cpu()
    out = np.zeros(2 * n)
    full_free = np.r_[free, free]
    out[full_free] = x
    out[np.r_[pins, pins + n]] = [0.0, span, 0.0, 0.0]
    info = (f"assemble {t1 - t0:.1f} s, symbolic {t2 - t1:.1f}, numeric {t3 - t2:.1f}, coarse {t4 - t3:.1f} "
            f"({nc} nodes), {steps} steps {t5 - t4:.1f} s, residual {res:.1e}")
    return out.reshape(2, n).T, info


def time_cpu():
    import time

    return time.process_time()


BAND = 0

if __name__ == "__main__":
    import os

    BAND = int(os.environ.get("BAND", "0"))
    main(int(sys.argv[1]), float(sys.argv[2]), float(sys.argv[3]), direct=len(sys.argv) < 5)
