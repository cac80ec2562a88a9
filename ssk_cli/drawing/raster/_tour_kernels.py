"""numba kernels of :mod:`ssk_cli.drawing.raster.tour` (imported only from there, inside its
functions, so that importing ssk does not import numba).

A tour is a cyclic order of n *items*, each with two endpoints in ``ends`` (2n, 2): item s
is entered at ``ends[2 s + flip[s]]`` and left at ``ends[2 s + 1 − flip[s]]`` (a stipple has
both ends equal). ``order[p]`` is the item at position p, ``pos[s]`` its position.
"""

from __future__ import annotations

import numpy as np
from ._jit import njit_cached


@njit_cached
def _dist(ends, e, f):
    dx = ends[e, 0] - ends[f, 0]
    dy = ends[e, 1] - ends[f, 1]
    return np.sqrt(dx * dx + dy * dy)


@njit_cached
def nearest_neighbour(ends, start, cell):
    """Greedy tour from item ``start``: always the nearest endpoint of an unvisited item (ties:
    the lower index), exact, found by rings of a bucket grid of side ``cell``.
    Returns (order (n,), flip (n,) int8)."""
    n = ends.shape[0] // 2
    lo0, lo1 = ends[:, 0].min(), ends[:, 1].min()
    nx = int((ends[:, 0].max() - lo0) / cell) + 1
    ny = int((ends[:, 1].max() - lo1) / cell) + 1
    m = ends.shape[0]
    cid = np.empty(m, np.int64)
    for e in range(m):
        cid[e] = int((ends[e, 1] - lo1) / cell) * nx + int((ends[e, 0] - lo0) / cell)
    items = np.argsort(cid, kind="mergesort")
    where = np.empty(m, np.int64)
    first = np.zeros(nx * ny + 1, np.int64)
    for e in range(m):
        first[cid[e] + 1] += 1
    for c in range(nx * ny):
        first[c + 1] += first[c]
    count = np.empty(nx * ny, np.int64)
    for c in range(nx * ny):
        count[c] = first[c + 1] - first[c]
    for k in range(m):
        where[items[k]] = k
    order = np.empty(n, np.int64)
    flip = np.zeros(n, np.int8)
    for step in range(n):
        if step == 0:
            best = 2 * start
        else:
            cur = 2 * order[step - 1] + 1 - flip[order[step - 1]]
            cx = int((ends[cur, 0] - lo0) / cell)
            cy = int((ends[cur, 1] - lo1) / cell)
            best = -1
            best_d = np.inf
            r = 0
            while True:
                for yy in range(max(0, cy - r), min(ny, cy + r + 1)):
                    edge_row = yy == cy - r or yy == cy + r
                    xx = max(0, cx - r)
                    while xx < min(nx, cx + r + 1):
                        c = yy * nx + xx
                        for k in range(first[c], first[c] + count[c]):
                            e = items[k]
                            d = _dist(ends, cur, e)
                            if d < best_d or (d == best_d and e < best):
                                best_d = d
                                best = e
                        if edge_row or xx == cx + r:
                            xx += 1
                        else:
                            xx = cx + r  # inner cells of this row were scanned by smaller rings
                if best >= 0 and best_d <= r * cell:
                    break
                if r > nx + ny:
                    break
                r += 1
        s = best // 2
        order[step] = s
        flip[s] = best - 2 * s
        for e in (2 * s, 2 * s + 1):  # take both ends out of their buckets
            c = cid[e]
            k = where[e]
            last = first[c] + count[c] - 1
            other = items[last]
            items[k] = other
            where[other] = k
            items[last] = e
            where[e] = last
            count[c] -= 1
    return order, flip


@njit_cached
def _end_in(s, flip):
    return 2 * s + flip[s]


@njit_cached
def _end_out(s, flip):
    return 2 * s + 1 - flip[s]


@njit_cached
def _reverse(order, pos, flip, i, j):
    """Reverse the cyclic run of positions i..j (inclusive), or its complement when shorter
    (the same cyclic tour traversed the other way); every item moved is flipped."""
    n = order.shape[0]
    length = (j - i) % n + 1
    if 2 * length > n:
        i, j = (j + 1) % n, (i - 1) % n
        length = n - length
    for k in range(length // 2):
        a = (i + k) % n
        b = (j - k) % n
        sa, sb = order[a], order[b]
        order[a], order[b] = sb, sa
        pos[sb], pos[sa] = a, b
        flip[sa] ^= 1
        flip[sb] ^= 1
    if length % 2 == 1:
        flip[order[(i + length // 2) % n]] ^= 1


@njit_cached
def _push(queue, queued, head, size, s):
    n = queue.shape[0]
    if not queued[s]:
        queue[(head + size) % n] = s
        queued[s] = True
        return size + 1
    return size


@njit_cached
def two_opt(ends, order, flip, neighbours, max_moves):
    """2-opt on oriented items with neighbour lists and a work queue (don't-look bits).

    A move removes edges (p, p+1) and (q, q+1), reverses p+1..q (items flipped) and adds the
    edges out(p)–out(q) and in(p+1)–in(q+1); only moves with a new edge to one of an
    endpoint's ``neighbours`` (k nearest endpoints) are tried, and only improving ones made, so
    the tour never gets longer. Returns the number of moves made."""
    n = order.shape[0]
    pos = np.empty(n, np.int64)
    for p in range(n):
        pos[order[p]] = p
    queue = np.empty(n, np.int64)
    queued = np.zeros(n, np.bool_)
    head, size = 0, 0
    for p in range(n):
        size = _push(queue, queued, head, size, order[p])
    moves = 0
    while size > 0 and moves < max_moves:
        s = queue[head]
        head = (head + 1) % n
        size -= 1
        queued[s] = False
        improved = True
        while improved and moves < max_moves:
            improved = False
            for role in range(2):
                p = pos[s]
                if role == 0:  # s at p: new edge out(p) - out(q)
                    a = _end_out(s, flip)
                    b = _end_in(order[(p + 1) % n], flip)
                else:          # s at p + 1: new edge in(p + 1) - in(q + 1)
                    a = _end_in(s, flip)
                    b = _end_out(order[(p - 1) % n], flip)
                old_a = _dist(ends, a, b)
                for k in range(neighbours.shape[1]):
                    f = neighbours[a, k]
                    if f < 0:
                        break
                    g_new = _dist(ends, a, f)
                    if g_new >= old_a:
                        break
                    t = f // 2
                    if t == s:
                        continue
                    if role == 0:
                        if f != _end_out(t, flip):
                            continue
                        i, j = p, pos[t]
                    else:
                        if f != _end_in(t, flip):
                            continue
                        i, j = (p - 1) % n, (pos[t] - 1) % n
                    if i == j or (j + 1) % n == i or (i + 1) % n == j:
                        continue
                    si, si1 = order[i], order[(i + 1) % n]
                    sj, sj1 = order[j], order[(j + 1) % n]
                    oi, ii1 = _end_out(si, flip), _end_in(si1, flip)
                    oj, ij1 = _end_out(sj, flip), _end_in(sj1, flip)
                    gain = (_dist(ends, oi, ii1) + _dist(ends, oj, ij1)
                            - _dist(ends, oi, oj) - _dist(ends, ii1, ij1))
                    if gain > 1e-12:
                        _reverse(order, pos, flip, (i + 1) % n, j)
                        moves += 1
                        for u in (si, si1, sj, sj1):
                            size = _push(queue, queued, head, size, u)
                        improved = True
                        break
                if improved:
                    break
    return moves


@njit_cached
def _move2(order, pos, flip, a, b, c, d):
    """The 2-opt move replacing edges {a,b}, {c,d} (items adjacent in either direction) by
    {a,c}, {b,d}, for items whose ends coincide (stipples)."""
    n = order.shape[0]
    if order[(pos[a] + 1) % n] != b:
        a, b, c, d = b, a, d, c
    _reverse(order, pos, flip, (pos[a] + 1) % n, pos[c])


@njit_cached
def or_opt(ends, order, flip, neighbours, max_moves):
    """Or-opt for points (both ends of an item equal): move a run of 1-3 consecutive items
    between two others near it (either way round) when that shortens the tour; the insertion
    edge is sought among the runs' ends' ``neighbours``. Made of 2-3 reversals. Never
    lengthens the tour. Returns the number of moves made."""
    n = order.shape[0]
    pos = np.empty(n, np.int64)
    for p in range(n):
        pos[order[p]] = p
    moves = 0
    changed = True
    while changed and moves < max_moves:
        changed = False
        for start in range(n):
            for length in range(1, 4):
                if length + 3 > n:
                    break
                p = start
                s1, s2 = order[p], order[(p + length - 1) % n]
                prv, nxt = order[(p - 1) % n], order[(p + length) % n]
                e1, e2 = 2 * s1, 2 * s2
                removed = (_dist(ends, 2 * prv, e1) + _dist(ends, e2, 2 * nxt)
                           - _dist(ends, 2 * prv, 2 * nxt))
                if removed <= 1e-12:
                    continue
                done = False
                for end in range(2):
                    e = e1 if end == 0 else e2
                    for k in range(neighbours.shape[1]):
                        f = neighbours[e, k]
                        if f < 0:
                            break
                        if _dist(ends, e, f) >= removed:
                            break
                        c = f // 2
                        q = pos[c]
                        if (q - p) % n < length or (q - p) % n == n - 1:
                            continue  # inside the run, or prv (its edge to s1 is removed)
                        for side in range(2):
                            cc = c if side == 0 else order[(q - 1) % n]
                            dd = order[(q + 1) % n] if side == 0 else c
                            if (pos[cc] - p) % n < length or (pos[dd] - p) % n < length:
                                continue
                            base = _dist(ends, 2 * cc, 2 * dd)
                            fwd = _dist(ends, 2 * cc, e1) + _dist(ends, e2, 2 * dd) - base
                            bwd = _dist(ends, 2 * cc, e2) + _dist(ends, e1, 2 * dd) - base
                            if removed - min(fwd, bwd) > 1e-12:
                                # prv S B cc dd -> prv B' S' dd ... as 2-opt steps on items
                                _move2(order, pos, flip, prv, s1, cc, dd)   # prv cc .. nxt s2 .. s1 dd
                                _move2(order, pos, flip, prv, cc, nxt, s2)  # prv nxt .. cc s2 .. s1 dd
                                if fwd < bwd:
                                    _move2(order, pos, flip, cc, s2, s1, dd)  # cc s1 .. s2 dd
                                moves += 1
                                changed = True
                                done = True
                                break
                        if done:
                            break
                    if done:
                        break
                if done:
                    break
    return moves
