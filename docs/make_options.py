"""Regenerate docs/options.md from the stages' options classes (ssk_cli/options.py).

Run: .venv/bin/python docs/make_options.py > docs/options.md
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from ssk_cli.options import describe  # noqa: E402
from ssk_cli.plan.options import CoverOptions  # noqa: E402
from ssk_cli.robot.options import ReachOptions  # noqa: E402
from ssk_cli.sim.options import LocalizeOptions, SimOptions  # noqa: E402
from ssk_cli.drawing.options import DrawingOptions  # noqa: E402
from ssk_cli.surface.options import LoadingOptions, PlaceOptions, SurfaceOptions, UnwrapOptions  # noqa: E402

#: (command, its options class, the core function that takes it)
STAGES = [
    ("reach", ReachOptions, "ssk_cli.robot.reach.compute_reach"),
    ("cover", CoverOptions, "ssk_cli.plan.cover.plan_cover"),
    ("simulate", SimOptions, "ssk_cli.sim.run.simulate"),
    ("strokes, map", DrawingOptions, "ssk_cli.drawing.load.read_drawing"),
    ("surface, unwrap, map", LoadingOptions, "ssk_cli.surface.load.load_surface_report"),
    ("surface", SurfaceOptions, "ssk_cli.surface.load.load_surface_report"),
    ("unwrap, map", UnwrapOptions, "ssk_cli.surface.unwrap.unwrap"),
    ("place, map", PlaceOptions, "ssk_cli.surface.place.place"),
    ("localize", LocalizeOptions, "ssk_cli.sim.registration.localize_scan"),
]

INTRO = """# ssk stage options

Each stage's options are declared once, in one dataclass (`ssk_cli/options.py` is the
framework): the default (from `ssk_cli/tolerances.py`), the unit, the help text and the check.
The command's flags are generated from it, the Python function takes it (or single fields as
keywords: `plan_cover(poses, reach, solver="ilp")`), and the artifact's provenance records its
`parameters()`. This page is generated from the classes (`docs/make_options.py`), so it always
matches the code; `ssk COMMAND --help` prints the same help texts.

An option without a flag is a knob of the Python API only. Messages name an option by its
keyword (`` `model_error` ``); the CLI prints the flag instead (`--model-error`).
"""


def _cell(value) -> str:
    if value is None:
        return "—"
    if isinstance(value, tuple):
        return "`" + ",".join(f"{v:g}" for v in value) + "`"
    if isinstance(value, float):
        return f"`{value:g}`"
    return f"`{value}`"


def render() -> str:
    out = [INTRO]
    for command, cls, function in STAGES:
        out.append(f"## `ssk {command}` — `{cls.__module__}.{cls.__name__}`\n")
        out.append(f"{(cls.__doc__ or '').strip()} Taken by `{function}`.\n")
        out.append("| flag | keyword | value | default | allowed | meaning |")
        out.append("|---|---|---|---|---|---|")
        for row in describe(cls):
            flag = f"`{row['flag']}`" if row["flag"] else "(Python only)"
            metavar = f"`{row['metavar']}`" if row["metavar"] else ""
            text = row["help"].replace("|", "\\|")
            allowed = f"`{row['allowed']}`" if row["allowed"] else ""
            out.append(f"| {flag} | `{row['keyword']}` | {metavar} | {_cell(row['default'])} | {allowed} | {text} |")
        out.append("")
    return "\n".join(out)


if __name__ == "__main__":
    sys.stdout.write(render())
