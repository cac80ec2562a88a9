"""A tall mural with the lift: part of a planned 6.4 x 2.0 m skyline drawn in simulation.

    python mural.py PLAN.h5 OUT_RUN.h5 [RUNS_PER_VISIT]

Takes the plan's lowest and highest base visits (the lift at its two extremes), keeps the first
RUNS_PER_VISIT (default 3) pen-down runs of each, and simulates that part: the base drives
between the two, the lift moves the arm up 1 m or so, the pen draws. Prints the lift heights and
the run's figures.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from ssk_cli import artifacts as A  # noqa: E402
from ssk_cli.sim.run import simulate  # noqa: E402


def part_of(plan: A.Plan, visits: list[int], runs_per_visit: int) -> A.Plan:
    """A complete plan of some runs of some base visits: the poses they draw, renumbered."""
    picked = [k for j in visits for k in np.flatnonzero(plan.sequence[:, 0] == j)[:runs_per_visit]]
    rows = plan.sequence[picked]
    keep = np.unique(np.concatenate([np.arange(f, l + 1) for _, f, l, _ in rows]))
    new = -np.ones(len(plan.poses.position), dtype=np.int64)
    new[keep] = np.arange(len(keep))
    p = plan.poses
    poses = p.replace(position=p.position[keep], normal=p.normal[keep], quaternion=p.quaternion[keep],
                      stroke=p.stroke[keep], xy=p.xy[keep], pressure=p.pressure[keep], uv=p.uv[keep],
                      face=p.face[keep])
    base_of = {j: k for k, j in enumerate(visits)}
    sequence = np.array([(base_of[int(b)], new[f], new[l], r) for b, f, l, r in rows], dtype=np.int64)
    point_base = np.zeros(len(keep), dtype=np.int64)
    for b, f, l, _ in sequence:                       # each pose drawn by the base of its run
        point_base[f:l + 1] = b
    layers = None if plan.run_layer is None else plan.run_layer[picked]
    return plan.replace(base_pose=plan.base_pose[visits], base_lift=plan.base_lift[visits], poses=poses,
                        point_base=point_base, sequence=sequence, base_path=None, run_layer=layers).validate()


def main(plan_path: str, out: str, runs_per_visit: int = 3) -> int:
    plan = A.load(plan_path, A.Plan)
    if plan.base_lift is None:
        print("the plan has no lift: plan it with 'ssk cover --lift 0,1'", file=sys.stderr)
        return 2
    visits = sorted({int(np.argmin(plan.base_lift)), int(np.argmax(plan.base_lift))})
    part = part_of(plan, visits, runs_per_visit)
    run = simulate(part, seed=0)
    A.save(run, out)
    print(f"mural part: base visits {visits} at lift {', '.join(f'{h:.2f}' for h in part.base_lift)} m, "
          f"{len(part.sequence)} runs, {len(part.poses.position)} poses at heights "
          f"{part.poses.position[:, 2].min():.2f}..{part.poses.position[:, 2].max():.2f} m")
    print(f"  contact {100 * run.contact_ratio:.1f} %, force {run.force_mean:.2f} ± {run.force_std:.2f} N, "
          f"ink error p95 {1000 * run.ink_error_p95:.2f} mm, {run.sim_time:.0f} s simulated")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], sys.argv[2], *(int(a) for a in sys.argv[3:4])))
