"""numba kernel of :mod:`ssk_cli.drawing.raster.flow` (imported only from its functions)."""

from __future__ import annotations

import numpy as np
from ._jit import njit_cached


@njit_cached
def _cell(x, y, W, H, ny, nx):
    c = int(x / W * nx)
    r = int((H - y) / H * ny)
    return min(max(r, 0), ny - 1), min(max(c, 0), nx - 1)


@njit_cached
def _clear(x, y, radius, line, arc, xs, ys, lid, sarc, head, nxt, bucket, nbx, nby):
    """No sample within ``radius`` of (x, y) but those of ``line`` within 2·radius of arc."""
    bx, by = int(x / bucket), int(y / bucket)
    reach = int(radius / bucket) + 1
    r2 = radius * radius
    for yy in range(max(0, by - reach), min(nby, by + reach + 1)):
        for xx in range(max(0, bx - reach), min(nbx, bx + reach + 1)):
            k = head[yy * nbx + xx]
            while k >= 0:
                dx = xs[k] - x
                dy = ys[k] - y
                if dx * dx + dy * dy < r2:
                    if not (lid[k] == line and abs(sarc[k] - arc) < 2.0 * radius + 1e-12):
                        return False
                k = nxt[k]
    return True


@njit_cached
def _direction(tx, ty, x, y, W, H, px, py):
    ny, nx = tx.shape
    r, c = _cell(x, y, W, H, ny, nx)
    dx, dy = tx[r, c], ty[r, c]
    if dx * px + dy * py < 0:
        dx, dy = -dx, -dy
    return dx, dy


@njit_cached
def _insert(k, x, y, line, arc, xs, ys, lid, sarc, head, nxt, bucket, nbx):
    """Store sample ``k`` at (x, y), metres, of ``line`` at signed arc length ``arc``, metres,
    into xs, ys, lid, sarc (max_samples,) and link it at the head of its bucket's list:
    head (nbx * nby,) the first sample of each ``bucket``-metre square, nxt (max_samples,) the
    next sample of the same square (-1: none)."""
    xs[k], ys[k], lid[k], sarc[k] = x, y, line, arc
    b = int(y / bucket) * nbx + int(x / bucket)
    nxt[k] = head[b]
    head[b] = k


@njit_cached
def _seed_beside_line(k0, k1, tx, ty, dsep, W, H, xs, ys, lid, sarc, head, nxt, bucket, nbx, nby):
    """A seed one dsep either side of the samples k0, k0 + 2, ... <= k1 of a line: (k, sx, sy)
    with k the sample beside which the clear seed (sx, sy), metres, lies, or (-1, 0, 0) when
    none is. tx, ty, dsep (ny, nx): the tangent field and the separation, metres."""
    ny, nx = dsep.shape
    for k in range(k0, k1 + 1, 2):
        r, c = _cell(xs[k], ys[k], W, H, ny, nx)
        d = dsep[r, c]
        if d <= 0:
            continue
        ux, uy = tx[r, c], ty[r, c]
        for side in (-1.0, 1.0):
            qx, qy = xs[k] - side * uy * d, ys[k] + side * ux * d
            if not (0 <= qx <= W and 0 <= qy <= H):
                continue
            rq, cq = _cell(qx, qy, W, H, ny, nx)
            dq = dsep[rq, cq]
            if dq > 0 and _clear(qx, qy, 0.99 * min(d, dq), -1, 0.0, xs, ys, lid, sarc, head, nxt,
                                 bucket, nbx, nby):
                return k, qx, qy
    return -1, 0.0, 0.0


@njit_cached
def _next_seed(parent, lines, next_seed, seeds, line_first, line_last, tx, ty, dsep, W, H,
               xs, ys, lid, sarc, head, nxt, bucket, nbx, nby):
    """The next seed: beside the samples of line ``parent`` or a later one of the ``lines``
    traced (line_first, line_last (max_samples,): each line's first and last sample; a line's
    first is moved to where its seeds resume), else the next clear one of ``seeds`` (m, 2),
    metres, from index ``next_seed``. Returns (found, sx, sy, parent, next_seed)."""
    ny, nx = dsep.shape
    while parent < lines:
        k, sx, sy = _seed_beside_line(line_first[parent], line_last[parent], tx, ty, dsep, W, H,
                                      xs, ys, lid, sarc, head, nxt, bucket, nbx, nby)
        if k >= 0:
            line_first[parent] = k  # resume this line's seeds from here next time
            return True, sx, sy, parent, next_seed
        parent += 1
    while next_seed < seeds.shape[0]:
        qx, qy = seeds[next_seed, 0], seeds[next_seed, 1]
        next_seed += 1
        rq, cq = _cell(qx, qy, W, H, ny, nx)
        dq = dsep[rq, cq]
        if dq > 0 and _clear(qx, qy, dq, -1, 0.0, xs, ys, lid, sarc, head, nxt, bucket, nbx, nby):
            return True, qx, qy, parent, next_seed
    return False, 0.0, 0.0, parent, next_seed


@njit_cached
def _grow(way, sx, sy, first, m, line, tx, ty, dsep, W, H, step, test, max_samples, max_turn,
          xs, ys, lid, sarc, head, nxt, bucket, nbx, nby):
    """Grow ``line`` from its seed (sx, sy), metres, along ``way`` (1.0 or -1.0) times the
    tangent field tx, ty (ny, nx) by midpoint (RK2) steps of ``step`` metres, storing samples
    from index ``m`` (the seed itself first when way > 0 and m == ``first``); stops at the
    drawing's edge, where dsep (ny, nx) is 0, nearer than ``test``·dsep to another sample,
    at a turn sharper than ``max_turn`` (cosine) or at max_samples - 1. Returns the new m."""
    ny, nx = dsep.shape
    rs, cs = _cell(sx, sy, W, H, ny, nx)
    x, y = sx, sy
    px, py = way * tx[rs, cs], way * ty[rs, cs]
    arc = 0.0
    while m < max_samples - 1:
        if way > 0 and arc == 0.0 and m == first:
            # the seed itself
            _insert(m, x, y, line, 0.0, xs, ys, lid, sarc, head, nxt, bucket, nbx)
            m += 1
        d1x, d1y = _direction(tx, ty, x, y, W, H, px, py)
        mx, my = x + 0.5 * step * d1x, y + 0.5 * step * d1y
        d2x, d2y = _direction(tx, ty, mx, my, W, H, d1x, d1y)
        if d2x * px + d2y * py < max_turn:
            break
        qx, qy = x + step * d2x, y + step * d2y
        if not (0 <= qx <= W and 0 <= qy <= H):
            break
        rq, cq = _cell(qx, qy, W, H, ny, nx)
        dq = dsep[rq, cq]
        a2 = arc + way * step
        if dq <= 0 or not _clear(qx, qy, test * dq, line, a2, xs, ys, lid, sarc, head, nxt,
                                 bucket, nbx, nby):
            break
        _insert(m, qx, qy, line, a2, xs, ys, lid, sarc, head, nxt, bucket, nbx)
        m += 1
        x, y, px, py, arc = qx, qy, d2x, d2y, a2
    return m


@njit_cached
def streamlines(tx, ty, dsep, W, H, step, test, bucket, seeds, max_samples, max_turn):
    """Evenly spaced streamlines (Jobard & Lefer 1997) with a separation that varies over the
    drawing. tx, ty (ny, nx): unit tangent field (sign free); dsep (ny, nx): separation,
    metres (0: draw nothing there); a line grows by midpoint (RK2) steps of ``step`` while no
    other sample lies within ``test``·dsep and it turns less than ``max_turn`` (cosine) a step;
    new seeds lie one dsep either side of each line's samples, then ``seeds`` (m, 2) in turn.
    Returns (xs, ys, line, arc) of the samples, arc = signed arc length from the line's seed."""
    nbx, nby = int(W / bucket) + 1, int(H / bucket) + 1
    head = np.full(nbx * nby, -1, np.int64)
    nxt = np.full(max_samples, -1, np.int64)
    xs = np.empty(max_samples)
    ys = np.empty(max_samples)
    lid = np.empty(max_samples, np.int64)
    sarc = np.empty(max_samples)
    line_first = np.empty(max_samples, np.int64)
    line_last = np.empty(max_samples, np.int64)
    m = 0
    lines = 0
    parent = 0
    next_seed = 0
    while m < max_samples - 2:
        found, sx, sy, parent, next_seed = _next_seed(parent, lines, next_seed, seeds, line_first, line_last,
                                                      tx, ty, dsep, W, H, xs, ys, lid, sarc, head, nxt,
                                                      bucket, nbx, nby)
        if not found:
            break
        first = m
        for way in (1.0, -1.0):
            m = _grow(way, sx, sy, first, m, lines, tx, ty, dsep, W, H, step, test, max_samples, max_turn,
                      xs, ys, lid, sarc, head, nxt, bucket, nbx, nby)
        line_first[lines] = first
        line_last[lines] = m - 1
        lines += 1
    return xs[:m].copy(), ys[:m].copy(), lid[:m].copy(), sarc[:m].copy()
