"""The arm posture along a pen-down run: one IK branch followed from the run's start.

The impedance controller's null space (the iiwa's elbow, and the round pen's roll) is free: a
posture spring toward one fixed rest posture lets the elbow drift across a long curved stroke
until a joint runs at its speed limit and the pen leaves the wall. Following the IK solution
along the run from the start posture (each solve seeded by the previous one) gives the posture
spring a target that stays on the start's branch and moves with the stroke.
"""

from __future__ import annotations

import numpy as np

SPACING = 0.01          # m of path between IK samples


def posture_path(world, positions: np.ndarray, quaternions: np.ndarray, q_start: np.ndarray,
                 spacing: float = SPACING) -> tuple[np.ndarray, np.ndarray]:
    """IK postures along a run: (s (K,) arc length m, q (K, 7) rad).

    positions (n, 3), quaternions (n, 4): the run's poses in drawing order; q_start (7,): the
    posture at its first pose. Samples lie about ``spacing`` apart (and at both ends); each IK
    is seeded by the previous sample, so the path stays on q_start's branch.
    """
    from .world import solve_ik

    seg = np.linalg.norm(np.diff(positions, axis=0), axis=1)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    targets = np.arange(0.0, cum[-1], spacing)[1:]
    idx = np.unique(np.concatenate([np.searchsorted(cum, targets), [len(positions) - 1]]))
    idx = idx[idx > 0]
    s, qs = [0.0], [np.asarray(q_start, float)]
    q = qs[0]
    for i in idx:
        q_new, err, _ = solve_ik(world, positions[i], quaternions[i], q_seed=q, iterations=60)
        if err < 5e-3:                         # keep the last good posture past an unreachable pose
            q = q_new
        s.append(float(cum[i]))
        qs.append(q)
    return np.asarray(s), np.asarray(qs)


def posture_at(s_path: np.ndarray, q_path: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Postures (T, 7) at arc lengths s (T,), linear between the samples of a posture path."""
    return np.stack([np.interp(s, s_path, q_path[:, j]) for j in range(q_path.shape[1])], axis=1)


def speed_profile(s_path: np.ndarray, q_path: np.ndarray, velocity_limit: np.ndarray, speed: float,
                  fraction: float = 0.5, window: float = 0.02) -> np.ndarray:
    """Pen speed (K,) m/s at the posture samples: ``speed`` unless a joint would then turn faster
    than ``fraction`` of its limit (velocity_limit (7,) rad/s), then slower; the slowest speed
    within ``window`` m either side applies, so the pen slows before it gets there."""
    ds = np.diff(s_path)
    if not len(ds):
        return np.full(len(s_path), float(speed))
    rate = np.max(np.abs(np.diff(q_path, axis=0)) / np.maximum(ds, 1e-9)[:, None] / velocity_limit, axis=1)
    seg = np.minimum(speed, fraction / np.maximum(rate, 1e-9))      # per segment between samples
    node = np.minimum(np.r_[seg[:1], seg], np.r_[seg, seg[-1:]])
    out = node.copy()
    for k, s in enumerate(s_path):
        near = np.abs(s_path - s) <= window
        out[k] = node[near].min()
    return out


def arc_schedule(length: float, s_nodes: np.ndarray, v_nodes: np.ndarray, dt: float,
                 ramp: float = 0.0) -> np.ndarray:
    """Arc length (T,) m reached at each control step (dt s) when the pen moves at the speed
    v_nodes (K,) m/s given at arc lengths s_nodes (K,), linear in between, up to ``length``:
    the time t(s) = integral of ds / v, inverted at t = dt, 2 dt, ... With ``ramp`` (s) the pen
    starts and ends at rest: the schedule is followed on the motion model's ramped clock
    (:func:`~ssk_cli.plan.motion.ramp_warp`: the speed rises smoothly from 0 over the first
    ``ramp`` s and falls to 0 over the last, ``ramped_time`` long in all), so the target's
    velocity never steps at a run's ends."""
    from ..plan.motion import ramp_warp, ramped_time

    if length <= 0:
        return np.array([0.0])
    grid = np.linspace(0.0, length, max(2, int(np.ceil(length / 1e-4)) + 1))
    v = np.maximum(np.interp(grid, s_nodes, v_nodes), 1e-3)
    t = np.concatenate([[0.0], np.cumsum(np.diff(grid) * 0.5 * (1 / v[1:] + 1 / v[:-1]))])
    total = ramped_time(t[-1], ramp)
    steps = max(1, int(np.ceil(total / dt)))
    clock = np.arange(1, steps + 1) * dt
    if total != t[-1]:
        clock = ramp_warp(clock, t[-1], ramp)
    return np.interp(clock, t, grid)
