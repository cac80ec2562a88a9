"""numba kernels of :mod:`ssk_cli.plan.ik_runs` (imported only from there, inside its functions,
so that importing ssk does not import numba).

:func:`dls_runs` is the damped-least-squares IK of :func:`ssk_cli.robot.ik._dls` — the same
update (position + weighted perpendicular-rotation task, damping that fades with the error,
posture pull in the null space, 0.4 rad step cap, joint clipping, the same stopping test) —
compiled, one pose after another along each run, each pose started from its predecessor's
joints. ``(J Jᵀ + λ²I)⁻¹`` is applied by a Cholesky solve instead of an explicit inverse (the
same matrix, SPD for λ > 0): the joints agree with ``_dls`` to rounding, not bit for bit. The
kernel proposes joints only: :mod:`.ik_runs` judges every pose by the robot's own FK
(:meth:`ssk_cli.robot.chain.ArmChain.fk`) and tolerances (``robot.ik._accept``).
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def _fk(pre, jaxes, revolute, Kj, KKj, post, q, origins, axes_w, T, M, tmp):
    """FK of one posture q (n,): joint origins/axes (n, 3) in the base frame into ``origins``,
    ``axes_w``; the tip transform (4, 4) into ``T``. ``Kj``/``KKj`` (n, 3, 3) each joint axis's
    cross-product matrix and its square (Rodrigues); ``M``, ``tmp`` (4, 4) scratch."""
    n = q.shape[0]
    for i in range(4):
        for j in range(4):
            M[i, j] = 1.0 if i == j else 0.0
    for k in range(n):
        for i in range(4):                    # M = M @ pre[k]
            for j in range(4):
                s = 0.0
                for m in range(4):
                    s += M[i, m] * pre[k, m, j]
                tmp[i, j] = s
        ax0, ax1, ax2 = jaxes[k, 0], jaxes[k, 1], jaxes[k, 2]
        for i in range(3):
            origins[k, i] = tmp[i, 3]
            axes_w[k, i] = tmp[i, 0] * ax0 + tmp[i, 1] * ax1 + tmp[i, 2] * ax2
        v = q[k]
        if revolute[k]:                       # M = tmp @ [R 0; 0 1], R = I + s K + (1 - c) K²
            sv, cv = np.sin(v), 1.0 - np.cos(v)
            for i in range(4):
                for j in range(3):
                    acc = tmp[i, j]
                    for m in range(3):
                        acc += tmp[i, m] * (sv * Kj[k, m, j] + cv * KKj[k, m, j])
                    M[i, j] = acc
                M[i, 3] = tmp[i, 3]
        else:                                 # M = tmp @ [I v a; 0 1]
            for i in range(4):
                for j in range(3):
                    M[i, j] = tmp[i, j]
                M[i, 3] = tmp[i, 3] + v * (tmp[i, 0] * ax0 + tmp[i, 1] * ax1 + tmp[i, 2] * ax2)
    for i in range(4):
        for j in range(4):
            s3 = 0.0
            for m in range(4):
                s3 += M[i, m] * post[m, j]
            T[i, j] = s3


@njit(cache=True)
def _chol_solve(A, b, out):
    """Solve A x = b for SPD A (6, 6) by Cholesky (A is overwritten with its factor)."""
    n = A.shape[0]
    for j in range(n):
        s = A[j, j]
        for k in range(j):
            s -= A[j, k] * A[j, k]
        A[j, j] = np.sqrt(s)
        for i in range(j + 1, n):
            s = A[i, j]
            for k in range(j):
                s -= A[i, k] * A[j, k]
            A[i, j] = s / A[j, j]
    for i in range(n):
        s = b[i]
        for k in range(i):
            s -= A[i, k] * out[k]
        out[i] = s / A[i, i]
    for i in range(n - 1, -1, -1):
        s = out[i]
        for k in range(i + 1, n):
            s -= A[k, i] * out[k]
        out[i] = s / A[i, i]


@njit(cache=True)
def _dls_one(pre, jaxes, revolute, Kj, KKj, post, lo, hi, target, tax, q, q_home, iterations, rotation_weight,
             damping, posture_gain, stop_position, stop_angle, S):
    """``robot.ik._dls`` for one target from joints q (n,), in place (``lo``/``hi`` the limits
    less 1e-6, ``S`` the scratch of :func:`_scratch`); returns the iterations run."""
    n = q.shape[0]
    origins, axes_w, T, M, tmp, J, A = S[0], S[1], S[2], S[3], S[4], S[5], S[6]
    e, y, y2, Jg, g, dq = S[7][0], S[7][1], S[7][2], S[7][3], S[8][0], S[8][1]
    for it in range(iterations):
        _fk(pre, jaxes, revolute, Kj, KKj, post, q, origins, axes_w, T, M, tmp)
        tip0, tip1, tip2 = T[0, 3], T[1, 3], T[2, 3]
        z0, z1, z2 = T[0, 2], T[1, 2], T[2, 2]
        ep0, ep1, ep2 = target[0] - tip0, target[1] - tip1, target[2] - tip2
        er0, er1, er2 = z1 * tax[2] - z2 * tax[1], z2 * tax[0] - z0 * tax[2], z0 * tax[1] - z1 * tax[0]
        dot = z0 * tax[0] + z1 * tax[1] + z2 * tax[2]
        if (np.sqrt(ep0 * ep0 + ep1 * ep1 + ep2 * ep2) < stop_position
                and np.sqrt(er0 * er0 + er1 * er1 + er2 * er2) < stop_angle and dot > 0):
            return it
        if dot < 0:                                   # backwards: push it sideways (cross(z, up))
            s0, s1, s2 = z1, -z0, 0.0
            sn = np.sqrt(s0 * s0 + s1 * s1)
            if sn < 1e-6:
                s0, s1, s2, sn = 1.0, 0.0, 0.0, 1.0
            er0, er1, er2 = s0 / sn, s1 / sn, s2 / sn
        for k in range(n):
            a0, a1, a2 = axes_w[k, 0], axes_w[k, 1], axes_w[k, 2]
            if revolute[k]:
                l0, l1, l2 = tip0 - origins[k, 0], tip1 - origins[k, 1], tip2 - origins[k, 2]
                J[0, k], J[1, k], J[2, k] = a1 * l2 - a2 * l1, a2 * l0 - a0 * l2, a0 * l1 - a1 * l0
                d = a0 * z0 + a1 * z1 + a2 * z2
                J[3, k] = rotation_weight * (a0 - d * z0)
                J[4, k] = rotation_weight * (a1 - d * z1)
                J[5, k] = rotation_weight * (a2 - d * z2)
            else:
                J[0, k], J[1, k], J[2, k] = a0, a1, a2
                J[3, k], J[4, k], J[5, k] = 0.0, 0.0, 0.0
        e[0], e[1], e[2] = ep0, ep1, ep2
        e[3], e[4], e[5] = rotation_weight * er0, rotation_weight * er1, rotation_weight * er2
        err = 0.0
        for i in range(6):
            err += e[i] * e[i]
        err = np.sqrt(err)
        fade = min(max(err / 0.02, 0.05), 1.0)
        lam2 = fade * fade * damping * damping
        for k in range(n):
            g[k] = posture_gain * fade * (q_home[k] - q[k])
        for i in range(6):
            s = 0.0
            for k in range(n):
                s += J[i, k] * g[k]
            Jg[i] = s
        for rep in range(2):                          # (J Jᵀ + λ²I) y = e, then = J g
            for i in range(6):
                for j in range(6):
                    s = 0.0
                    for k in range(n):
                        s += J[i, k] * J[j, k]
                    A[i, j] = s + (lam2 if i == j else 0.0)
            if rep == 0:
                _chol_solve(A, e, y)
            else:
                _chol_solve(A, Jg, y2)
        step = 0.0
        for k in range(n):
            s = g[k]
            for i in range(6):
                s += J[i, k] * (y[i] - y2[i])
            dq[k] = s
            step += s * s
        scale = min(1.0, 0.4 / max(np.sqrt(step), 1e-12))
        for k in range(n):
            q[k] = min(max(q[k] + dq[k] * scale, lo[k]), hi[k])
    return iterations


@njit(cache=True)
def _errors_one(pre, jaxes, revolute, Kj, KKj, post, q, target, tax, S):
    T = S[2]
    _fk(pre, jaxes, revolute, Kj, KKj, post, q, S[0], S[1], T, S[3], S[4])
    d0, d1, d2 = target[0] - T[0, 3], target[1] - T[1, 3], target[2] - T[2, 3]
    c = T[0, 2] * tax[0] + T[1, 2] * tax[1] + T[2, 2] * tax[2]
    return np.sqrt(d0 * d0 + d1 * d1 + d2 * d2), np.arccos(min(max(c, -1.0), 1.0))


@njit(cache=True)
def _scratch(n):
    """Working arrays of one solve: origins, axes (n, 3), T, M, tmp (4, 4), J (6, n), A (6, 6),
    four 6-vectors, two n-vectors."""
    return (np.empty((n, 3)), np.empty((n, 3)), np.empty((4, 4)), np.empty((4, 4)), np.empty((4, 4)),
            np.empty((6, n)), np.empty((6, 6)), np.empty((4, 6)), np.empty((2, n)))


@njit(cache=True)
def dls_runs(pre, jaxes, revolute, post, lower, upper, q_home, targets, tax, runs, start, use, q_out, reached,
             iterations, rotation_weight, damping, posture_gain, stop_position, stop_angle, tol_position,
             tol_angle):
    """The IK of targets (N, 3) m with unit pen axes ``tax`` (N, 3), base frame, run by run:
    ``runs`` (R + 1,) the first row of each run (and N). A row with ``use`` is started from the
    previous row of its run when that one was reached (its joints, the nearest posture on the same
    branch), else from ``start`` (N, n) clipped into the limits; rows without ``use`` are skipped
    (not reached). Writes the joints into ``q_out`` (N, n) and ``reached`` (N,) by the kernel's
    own FK against ``tol_position`` m / ``tol_angle`` rad (the caller re-judges); returns the
    total DLS iterations run."""
    n = q_out.shape[1]
    S = _scratch(n)
    Kj, KKj = np.zeros((n, 3, 3)), np.empty((n, 3, 3))
    for k in range(n):
        a0, a1, a2 = jaxes[k, 0], jaxes[k, 1], jaxes[k, 2]
        Kj[k, 0, 1], Kj[k, 0, 2], Kj[k, 1, 0], Kj[k, 1, 2], Kj[k, 2, 0], Kj[k, 2, 1] = -a2, a1, a2, -a0, -a1, a0
        KKj[k] = Kj[k] @ Kj[k]
    lo, hi = lower + 1e-6, upper - 1e-6
    q = np.empty(n)
    total = 0
    for r in range(runs.shape[0] - 1):
        for i in range(runs[r], runs[r + 1]):
            if use[i] and i > runs[r] and reached[i - 1]:
                q[:] = q_out[i - 1]
            else:
                for k in range(n):
                    q[k] = min(max(start[i, k], lower[k]), upper[k])
            reached[i] = False
            if use[i]:
                total += _dls_one(pre, jaxes, revolute, Kj, KKj, post, lo, hi, targets[i], tax[i], q, q_home,
                                  iterations, rotation_weight, damping, posture_gain, stop_position, stop_angle, S)
                pe, ae = _errors_one(pre, jaxes, revolute, Kj, KKj, post, q, targets[i], tax[i], S)
                inside = True
                for k in range(n):
                    if q[k] < lower[k] - 1e-9 or q[k] > upper[k] + 1e-9:
                        inside = False
                reached[i] = inside and pe < tol_position and ae < tol_angle
            q_out[i] = q
    return total
