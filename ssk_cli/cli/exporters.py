"""The exporters of ``ssk export``, by artifact kind (CSV, JSON, PLY, ROS 2 bags).

An exporter is ``export_<kind>(artifact, fmt) -> dict[str, bytes]``: file names relative
to the output (``""`` = the output path itself) mapped to their bytes; the CLI writes them.
The exporters live with their stage (``plan/export_plan.py``, ``sim/export_run.py``); the
registry that dispatches over every kind lives here, in the one layer that may import both
``plan`` and ``sim`` (tests/unit/test_layering.py reads the "module:function" strings too).
"""

from __future__ import annotations

import importlib

from ..errors import UsageError

#: ``--format joints``: a plan's (or a run's plan's) joint trajectory as CSV in the robot's joint names
JOINTS = "ssk_cli.plan.export_joints:export_joints"

#: artifact kind -> "module:function"
EXPORTERS = {
    "poses": "ssk_cli.plan.export_plan:export_poses",
    "plan": "ssk_cli.plan.export_plan:export_plan",
    "run": "ssk_cli.sim.export_run:export_run",
}


def export(art, fmt: str, from_run: int | None = None) -> dict[str, bytes]:
    """``{name: bytes}`` of ``art`` in ``fmt``; ``from_run`` (plans only): resume at that
    0-based row of the plan's ``sequence``."""
    if fmt == "joints":
        return _export_joints(art, from_run)
    target = EXPORTERS.get(art.kind)
    if target is None:
        raise UsageError(f"cannot export an artifact of kind '{art.kind}' (can: {', '.join(sorted(EXPORTERS))})")
    module, func = target.split(":")
    try:
        fn = getattr(importlib.import_module(module), func)
    except (ImportError, AttributeError):
        raise UsageError(f"export of '{art.kind}' artifacts is not available in this ssk build") from None
    if from_run is None:
        return fn(art, fmt)
    if art.kind != "plan":
        raise UsageError(f"`from_run` applies to plans (a row of their sequence), not to a {art.kind} artifact")
    if not 0 <= from_run < len(art.sequence):
        raise UsageError(f"`from_run` {from_run} is not a row of the plan's sequence (0..{len(art.sequence) - 1})")
    return fn(art, fmt, first_run=int(from_run))


def _export_joints(art, from_run: int | None) -> dict[str, bytes]:
    """The joint-trajectory CSV of a plan, or of the plan a run holds (the joints it followed)."""
    if art.kind not in ("plan", "run"):
        raise UsageError(f"`format` joints takes a plan or a run (its plan's joints), not a {art.kind} artifact")
    plan = art if art.kind == "plan" else art.plan
    if plan is not None and from_run is not None and not 0 <= from_run < len(plan.sequence):
        raise UsageError(f"`from_run` {from_run} is not a row of the plan's sequence (0..{len(plan.sequence) - 1})")
    module, func = JOINTS.split(":")
    return getattr(importlib.import_module(module), func)(plan, int(from_run or 0))
