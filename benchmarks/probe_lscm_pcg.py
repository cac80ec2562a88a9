"""Probe (issue 23, round 6): LSCM's pinned system on the 30 x 8 m facade solved by conjugate
gradients with a pyamg multigrid preconditioner, against CHOLMOD (ssk_cli/surface/unwrap.py).

Not a bench section and not used by ssk: it records how the negative result in
benchmarks/RESULTS.md ("round 6, iterative LSCM") was measured. Needs ``pip install pyamg``.

    python benchmarks/probe_lscm_pcg.py VERTICES {sa|rootnode} STEPS CYCLE
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

sys.path[:0] = [str(Path(__file__).parent), str(Path(__file__).parents[1])]


def main(n: int, kind: str, steps: int, cycle: str) -> None:
    import pyamg
    from bench_cloud_big import facade_mesh_ply
    from scipy import sparse
    from scipy.sparse.linalg import cg

    from ssk_cli.surface import unwrap as U
    from ssk_cli.surface.ply import read_simple_ply

    columns = int(round(np.sqrt(n * 30 / 8)))
    v, f = read_simple_ply(facade_mesh_ply(columns, int(round(n / columns))))
    v, f = np.asarray(v, float), np.asarray(f, np.int64)
    surface = type("S", (), {"vertices": v, "faces": f})()
    boundary, edges = U._check_disk(surface)
    n = len(v)
    t = time.process_time()
    ref = U._lscm(v, f, boundary, edges)
    print(f"CHOLMOD {time.process_time() - t:.1f} CPU s", flush=True)
    pins = U._far_apart_pins(v, boundary)
    span = float(np.linalg.norm(v[pins[1]] - v[pins[0]]))
    rows, cols, values = U.lscm_triplets(v, f, edges)
    off = rows != cols
    matrix = sparse.coo_matrix((np.r_[values, values[off]], (np.r_[rows, cols[off]], np.r_[cols, rows[off]])),
                               shape=(2 * n, 2 * n)).tocsr()
    perm = np.empty(2 * n, np.int64)          # interleave (u_i, v_i): 2 x 2 blocks for pyamg
    perm[0::2], perm[1::2] = np.arange(n), np.arange(n) + n
    matrix = matrix[perm][:, perm]
    fixed = np.r_[2 * pins, 2 * pins + 1]
    known = np.zeros(2 * n)
    known[2 * pins[1]] = span
    free = np.ones(2 * n, bool)
    free[fixed] = False
    rhs = -(matrix[:, fixed] @ known[fixed])[free]
    block = matrix[free][:, free].tocsr()
    # warm start and near-null space: the best-fit-plane projection moved onto the pins
    centred = v - v.mean(axis=0)
    axes = np.linalg.svd(centred[:: max(1, n // 100_000)], full_matrices=False)[2]
    z = centred @ axes[0] + 1j * (centred @ axes[1])
    if np.sum(((z[f[:, 1]] - z[f[:, 0]]).conjugate() * (z[f[:, 2]] - z[f[:, 0]])).imag) < 0:
        z = z.conjugate()
    z = (z - z[pins[0]]) * (span / (z[pins[1]] - z[pins[0]]))
    plane = np.stack([z.real, z.imag], axis=1)
    near = np.zeros((2 * n, 4))
    near[0::2, 0] = near[1::2, 1] = 1.0
    near[0::2, 2], near[1::2, 2], near[0::2, 3], near[1::2, 3] = plane[:, 0], plane[:, 1], -plane[:, 1], plane[:, 0]
    t = time.process_time()
    build = pyamg.smoothed_aggregation_solver if kind == "sa" else pyamg.rootnode_solver
    solver = build(block.tobsr(blocksize=(2, 2)), B=near[free], symmetry="symmetric", max_coarse=500)
    print(f"{kind} setup {time.process_time() - t:.1f} CPU s, operator complexity "
          f"{solver.operator_complexity():.2f}", flush=True)
    count = [0]

    def report(x):
        count[0] += 1
        if count[0] % 10 == 0:
            residual = np.linalg.norm(rhs - block @ x) / np.linalg.norm(rhs)
            print(f"step {count[0]}: relative residual {residual:.2e}, {time.process_time() - t:.1f} CPU s",
                  flush=True)

    x = cg(block, rhs, x0=plane.ravel()[free], rtol=1e-10, atol=0.0, maxiter=steps,
           M=solver.aspreconditioner(cycle=cycle), callback=report)[0]
    full = np.zeros(2 * n)
    full[free], full[fixed] = x, known[fixed]
    print(f"max |dUV| against CHOLMOD {1000 * np.abs(full.reshape(n, 2) - ref).max():.2f} mm")


if __name__ == "__main__":
    main(int(float(sys.argv[1])), sys.argv[2], int(sys.argv[3]), sys.argv[4])
