"""Set cover on a boolean cover matrix (rows = points to cover, columns = candidates).

``matrix[i, j]`` is true when candidate ``j`` covers point ``i``. Solvers take any
``scipy.sparse`` matrix (or a dense bool array) and return candidate column indices.

- :func:`greedy_cover` — the paper's Algorithm 1, line 4: repeatedly the candidate that
  covers the most still-uncovered points (a ln(n)-approximation).
- :func:`ilp_cover` — the exact minimum set cover ``min 1ᵀx  s.t.  A x ≥ 1, x ∈ {0,1}``
  with HiGHS, warm-started, under a time limit; reports the proven lower bound and gap.
- :func:`reduce_instance` — exact reductions that keep the optimum: identical rows,
  dominated rows and dominated columns.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import GeometryError, UsageError


#: the ILP's deterministic stop: branch-and-bound nodes (beside the time limit)
NODE_LIMIT = 2000


@dataclass
class CoverResult:
    """Outcome of :func:`ilp_cover`.

    chosen : sorted candidate indices (columns of the matrix given)
    optimal : True when HiGHS proved the cover minimal
    lower_bound : proven lower bound on the number of candidates any cover needs
    gap : (len(chosen) - lower_bound) / len(chosen), 0 when optimal
    status : HiGHS model status text
    """

    chosen: list[int]
    optimal: bool
    lower_bound: int
    gap: float
    status: str = ""
    extra: dict = field(default_factory=dict)


def as_csr(matrix):
    """The cover matrix as a ``scipy.sparse.csr_matrix`` of int8 zeros and ones."""
    import scipy.sparse as sp

    csr = sp.csr_matrix(matrix, dtype=np.int8, copy=True)
    csr.data[:] = 1
    csr.eliminate_zeros()
    csr.sum_duplicates()
    csr.sort_indices()
    return csr


def _check_coverable(csr) -> None:
    row_counts = np.diff(csr.indptr)
    bare = np.flatnonzero(row_counts == 0)
    if bare.size:
        raise GeometryError(
            f"{bare.size} of {csr.shape[0]} points are covered by no candidate (first: row {bare[0]}); "
            f"add candidates that reach them")


def greedy_cover(matrix) -> list[int]:
    """Greedy set cover: the candidate covering the most uncovered points, until all are.

    matrix : (n_points, n_candidates) bool, sparse or dense
    Returns the chosen column indices in the order chosen (ties: the lowest index).
    Each step is one sparse matrix-vector product, O(nnz).
    """
    csr = as_csr(matrix)
    n_points = csr.shape[0]
    if n_points == 0:
        return []
    _check_coverable(csr)
    csc = csr.tocsc()
    by_column = csr.T.tocsr()  # candidates x points, for the counts
    uncovered = np.ones(n_points, dtype=np.float64)
    chosen: list[int] = []
    remaining = n_points
    while remaining:
        gains = by_column @ uncovered
        best = int(np.argmax(gains))
        if gains[best] <= 0:  # cannot happen after _check_coverable
            raise GeometryError("greedy cover stalled: some points are covered by no candidate")
        chosen.append(best)
        rows = csc.indices[csc.indptr[best]:csc.indptr[best + 1]]
        remaining -= int(uncovered[rows].sum())
        uncovered[rows] = 0.0
    return chosen


def prune_redundant(matrix, chosen) -> list[int]:
    """``chosen`` (a cover of ``matrix`` (n_points, n_candidates)) without the columns whose
    points all stay covered by the others, dropped smallest first (greedy's early picks often
    become redundant once later ones cover their points). Order of the rest kept."""
    csc = as_csr(matrix).tocsc()
    count = np.zeros(csc.shape[0], dtype=np.int64)
    for c in chosen:
        count[csc.indices[csc.indptr[c]:csc.indptr[c + 1]]] += 1
    dropped = set()
    for c in sorted(chosen, key=lambda c: (csc.indptr[c + 1] - csc.indptr[c], c)):
        rows = csc.indices[csc.indptr[c]:csc.indptr[c + 1]]
        if np.all(count[rows] >= 2):
            count[rows] -= 1
            dropped.add(c)
    return [c for c in chosen if c not in dropped]


def members_matrix(members: list, n_points: int):
    """(n_points, K) sparse bool cover matrix from K arrays of the row indices each column covers."""
    import scipy.sparse as sp

    if not members:
        return sp.csr_matrix((n_points, 0), dtype=np.int8)
    cols = np.concatenate([np.full(len(m), k) for k, m in enumerate(members)])
    rows = np.concatenate(members).astype(np.int64) if cols.size else np.zeros(0, dtype=np.int64)
    data = np.ones(len(rows), dtype=np.int8)
    return sp.csc_matrix((data, (rows, cols)), shape=(n_points, len(members))).tocsr()


def sample_until_covered(sample, merge, n_points: int, count: int, *, max_rounds: int = 12,
                         cap: int | None = None):
    """Algorithm 1 line 2 for any candidate sampler: ``sample(k, seeds)`` (seeds = indices of the
    points to sample around, None = all) returns candidates with ``members`` (index arrays);
    ``merge(a, b)`` joins two such sets. Samples ``count``, then more around the still-uncovered
    points (max(count // 4, 8 × uncovered, 64), at most ``cap``) until every point is covered or
    ``max_rounds`` rounds pass. Returns (candidates, uncovered point indices)."""
    cands = sample(count, None)
    covered = np.zeros(n_points, dtype=bool)
    for m in cands.members:
        covered[m] = True
    for _ in range(max_rounds):
        missing = np.flatnonzero(~covered)
        if missing.size == 0:
            break
        k = max(count // 4, 8 * missing.size, 64)
        extra = sample(k if cap is None else min(k, cap), missing)
        if extra.members:
            cands = merge(cands, extra)
            for m in extra.members:
                covered[m] = True
    return cands, np.flatnonzero(~covered)


def is_cover(matrix, chosen) -> bool:
    """True when the columns ``chosen`` cover every row of ``matrix``."""
    csr = as_csr(matrix)
    if csr.shape[0] == 0:
        return True
    pick = np.zeros(csr.shape[1], dtype=np.float64)
    pick[np.asarray(list(chosen), dtype=np.int64)] = 1.0
    return bool(np.all(csr @ pick > 0))


def _row_keys(csr, rng_seed: int = 12345) -> np.ndarray:
    """Two random 64-bit projections of each row: equal sets give equal keys."""
    rng = np.random.default_rng(rng_seed)
    weights = rng.uniform(1.0, 2.0, size=(csr.shape[1], 2))
    keys = csr.astype(np.float64) @ weights
    counts = np.diff(csr.indptr).astype(np.float64)[:, None]
    return np.hstack([counts, keys])


def _dedupe_rows(csr, rows: np.ndarray) -> np.ndarray:
    """Indices (into ``rows``) of the first of each group of identical rows."""
    sub = csr[rows]
    keys = _row_keys(sub)
    _, first, inverse = np.unique(keys, axis=0, return_index=True, return_inverse=True)
    inverse = inverse.ravel()
    # exact check: every row must equal the representative of its key group
    diff = sub - sub[first[inverse]]
    if diff.nnz and np.any(diff.data != 0):  # a hash collision: fall back to exact bytes keys
        seen: dict[bytes, int] = {}
        keep = []
        for i in range(sub.shape[0]):
            key = sub.indices[sub.indptr[i]:sub.indptr[i + 1]].tobytes()
            if key not in seen:
                seen[key] = i
                keep.append(i)
        return np.asarray(keep, dtype=np.int64)
    return np.sort(first)


def _dominated(overlap, sizes: np.ndarray) -> np.ndarray:
    """Mask of sets dominated by another set (a subset of it; equal sets keep the lowest index).

    overlap : (k, k) sparse, overlap[a, b] = |set a ∩ set b|
    sizes : (k,) set sizes
    """
    coo = overlap.tocoo()
    a, b, common = coo.row, coo.col, coo.data
    subset = (a != b) & (common == sizes[a])
    strictly = sizes[b] > sizes[a]
    tie_lower = (sizes[b] == sizes[a]) & (b < a)
    mask = np.zeros(len(sizes), dtype=bool)
    mask[a[subset & (strictly | tie_lower)]] = True
    return mask


#: skip row dominance when the row-overlap matrix could hold more entries than this
MAX_OVERLAP_PAIRS = 5e7


def reduce_instance(matrix, *, row_dominance: bool = True, max_rows_for_dominance: int = 20000,
                    max_rounds: int = 10) -> tuple[np.ndarray, np.ndarray]:
    """Exact reductions of a set-cover instance that keep its optimum value.

    - identical rows (points covered by the same candidates): keep one;
    - dominated rows: a point whose candidates include all of another point's candidates is
      covered whenever that point is (only when at most ``max_rows_for_dominance`` rows remain);
    - dominated columns: a candidate whose covered set is a subset of another's (ties keep the
      lower index).
    Repeated until nothing changes. Returns (rows kept, columns kept), sorted indices into the
    original matrix; any cover of ``matrix[rows][:, cols]`` covers ``matrix``.
    """
    csr = as_csr(matrix)
    rows = np.arange(csr.shape[0], dtype=np.int64)
    cols = np.arange(csr.shape[1], dtype=np.int64)
    if csr.shape[0] == 0:
        return rows, cols[:0]
    _check_coverable(csr)
    for _ in range(max_rounds):
        n_rows, n_cols = len(rows), len(cols)
        rows = rows[_dedupe_rows(csr[rows][:, cols], np.arange(len(rows)))]
        # dominated columns first (candidates x candidates is small), which makes more rows equal
        col_sets = csr[rows][:, cols].T.tocsr().astype(np.int32)
        overlap = (col_sets @ col_sets.T).tocsr()
        sizes = np.diff(col_sets.indptr)
        cols = cols[~_dominated(overlap, sizes) & (sizes > 0)]
        rows = rows[_dedupe_rows(csr[rows][:, cols], np.arange(len(rows)))]
        sub = csr[rows][:, cols].astype(np.int32)
        pairs = float(np.sum(np.diff(sub.tocsc().indptr).astype(float) ** 2))  # ≥ nnz of sub·subᵀ
        if row_dominance and len(rows) <= max_rows_for_dominance and pairs <= MAX_OVERLAP_PAIRS:
            # row i is implied by row k when cand(k) ⊆ cand(i): drop the superset row i
            overlap = (sub @ sub.T).tocoo()
            sizes = np.diff(sub.indptr)
            a, b, common = overlap.row, overlap.col, overlap.data
            superset_of_other = (a != b) & (common == sizes[b]) & (sizes[a] > sizes[b])
            drop = np.zeros(len(rows), dtype=bool)
            drop[a[superset_of_other]] = True
            rows = rows[~drop]
        if len(rows) == n_rows and len(cols) == n_cols:
            break
    return rows, cols


def _quiet_highs(highspy):
    """A silent ``Highs`` instance. Its C++ constructor prints a banner on file descriptor 1,
    which would corrupt an artifact piped to stdout; send that descriptor to /dev/null meanwhile."""
    from ..files import silenced

    with silenced(1):
        h = highspy.Highs()
        h.setOptionValue("output_flag", False)
    return h


def _model(highspy, sub, *, integer: bool):
    """A silent HiGHS instance holding min 1ᵀx s.t. sub·x ≥ 1, 0 ≤ x ≤ 1 (x integer if asked)."""
    n_rows, n_cols = sub.shape
    sub = sub.tocsc()
    lp = highspy.HighsLp()
    lp.num_col_ = n_cols
    lp.num_row_ = n_rows
    lp.col_cost_ = np.ones(n_cols)
    lp.col_lower_ = np.zeros(n_cols)
    lp.col_upper_ = np.ones(n_cols)
    lp.row_lower_ = np.ones(n_rows)
    lp.row_upper_ = np.full(n_rows, highspy.kHighsInf)
    lp.a_matrix_.format_ = highspy.MatrixFormat.kColwise
    lp.a_matrix_.start_ = sub.indptr.astype(np.int32)
    lp.a_matrix_.index_ = sub.indices.astype(np.int32)
    lp.a_matrix_.value_ = np.ones(sub.nnz)
    if integer:
        lp.integrality_ = [highspy.HighsVarType.kInteger] * n_cols
    h = _quiet_highs(highspy)
    h.setOptionValue("threads", 1)
    h.passModel(lp)
    return h


def lp_lower_bound(matrix, *, time_limit: float = 10.0) -> int:
    """A proven lower bound on the size of any cover: ⌈optimum of the LP relaxation⌉, computed
    on the reduced instance (the reductions keep the optimum, so the bound holds for
    ``matrix``). Returns 1 for a non-empty instance if the LP does not finish in time."""
    import highspy

    csr = as_csr(matrix)
    if csr.shape[0] == 0:
        return 0
    rows, cols = reduce_instance(csr)
    h = _model(highspy, csr[rows][:, cols], integer=False)
    h.setOptionValue("time_limit", float(time_limit))
    h.run()
    if h.getModelStatus() != highspy.HighsModelStatus.kOptimal:
        return 1
    return max(1, int(math.ceil(h.getInfo().objective_function_value - 1e-6)))


def ilp_cover(matrix, *, warm_start=None, time_limit: float = 60.0, seed: int = 0,
              reduce: bool = True, node_limit: int = NODE_LIMIT) -> CoverResult:
    """Minimum set cover by integer programming with HiGHS.

    matrix : (n_points, n_candidates) bool, sparse or dense
    warm_start : a feasible cover (column indices), e.g. from :func:`greedy_cover`; HiGHS starts
        from it, so the result is never worse than it.
    time_limit : seconds; when it runs out the best cover found is returned with its gap.
    node_limit : branch-and-bound nodes; the deterministic stop (HiGHS runs single-threaded, so
        a run that ends on it gives the same cover on any machine for the same seed).
    reduce : apply :func:`reduce_instance` first (the optimum value is unchanged).
    """
    import highspy

    if time_limit <= 0:
        raise UsageError(f"the ILP time limit must be positive, got {time_limit} s")
    csr = as_csr(matrix)
    n_points, n_cand = csr.shape
    if n_points == 0:
        return CoverResult([], True, 0, 0.0, "empty")
    _check_coverable(csr)
    if warm_start is None:
        warm_start = greedy_cover(csr)
    warm_start = sorted(set(int(j) for j in warm_start))
    if not is_cover(csr, warm_start):
        raise UsageError("the warm start given to the ILP is not a cover")
    if reduce:
        rows, cols = reduce_instance(csr)
    else:
        rows, cols = np.arange(n_points), np.arange(n_cand)
    sub = csr[rows][:, cols].tocsc()
    # map the warm start onto the reduced columns: a dropped column is dominated by a kept one
    col_pos = {int(c): i for i, c in enumerate(cols)}
    start = np.zeros(len(cols))
    for j in warm_start:
        if j in col_pos:
            start[col_pos[j]] = 1.0
    if not np.all(sub.tocsr() @ start > 0):
        start = np.zeros(len(cols))
        start[greedy_cover(sub)] = 1.0

    h = _model(highspy, sub, integer=True)
    h.setOptionValue("time_limit", float(time_limit))
    h.setOptionValue("random_seed", int(seed))
    h.setOptionValue("mip_rel_gap", 0.0)
    h.setOptionValue("mip_max_nodes", int(node_limit))
    sol = highspy.HighsSolution()
    sol.col_value = list(start)
    sol.value_valid = True
    h.setSolution(sol)
    h.run()
    status = h.getModelStatus()
    info = h.getInfo()
    values = np.asarray(h.getSolution().col_value) if info.primal_solution_status else start
    picked = np.flatnonzero(np.asarray(values) > 0.5)
    if not np.all(sub.tocsr() @ (np.asarray(values) > 0.5).astype(float) > 0):
        picked = np.flatnonzero(start > 0.5)  # no better incumbent: keep the warm start
    chosen = sorted(int(cols[k]) for k in picked)
    if len(chosen) > len(warm_start):
        chosen = warm_start
    optimal = status == highspy.HighsModelStatus.kOptimal
    bound = float(info.mip_dual_bound)
    if not math.isfinite(bound):
        bound = 1.0
    lower = len(chosen) if optimal else max(1, int(math.ceil(bound - 1e-6)))
    lower = min(lower, len(chosen))
    gap = 0.0 if len(chosen) == 0 else (len(chosen) - lower) / len(chosen)
    return CoverResult(chosen, optimal or lower == len(chosen), lower, float(gap),
                       h.modelStatusToString(status),
                       {"rows": int(len(rows)), "columns": int(len(cols)),
                        "mip_nodes": int(getattr(info, "mip_node_count", 0))})
