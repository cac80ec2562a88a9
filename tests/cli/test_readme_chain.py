"""The README's command table, run as written, in order (issue 13: it used to end in an error).

The scan comes from the ``ssk canvas`` row, the drawing is the bundled line drawing; every row's
example runs with the project's ``ssk`` in one folder, except ``simulate`` (minutes of physics
for a 2.7 m mural; tests/cli/test_sim_cli.py covers it) and ``localize`` (it takes a robot's
scan at a base visit, not the whole wall's; tests/cli/test_localize_cli.py covers it). The plan
must be complete, every pose IK-verified, and need more than one height: the lift is used.
"""

from __future__ import annotations

import re
import shlex
import shutil

import numpy as np

from ssk_cli import artifacts as A
from tests.conftest import ROOT, run_ssk

ROW = re.compile(r"^\| `ssk (\w+)` \|.*\| `(ssk [^`]+)` \|\s*$")


def readme_rows() -> list[tuple[str, list[str]]]:
    rows = []
    for line in (ROOT / "README.md").read_text().splitlines():
        m = ROW.match(line)
        if m:
            rows.append((m.group(1), shlex.split(m.group(2))[1:]))
    return rows


def test_the_readme_table_runs_in_order(tmp_path, monkeypatch, warm_cache):
    # the stock 3-D reach table computed once per test run, not in the user's ~/.cache/ssk
    monkeypatch.setenv("SSK_CACHE", str(warm_cache(tmp_path / "cache")))
    rows = readme_rows()
    names = [name for name, _ in rows]
    assert {"strokes", "place", "reach", "cover", "canvas"} <= set(names)
    shutil.copy(ROOT / "assets" / "drawings" / "ssk_line_drawing.svg", tmp_path / "drawing.svg")
    canvas = [r for r in rows if r[0] == "canvas"]
    for _name, args in canvas + [r for r in rows if r[0] not in ("canvas", "simulate", "localize")]:
        proc = run_ssk(*args, cwd=tmp_path)
        assert proc.returncode == 0, f"ssk {' '.join(args)}: {proc.stderr.decode()}"
    plan = A.load(tmp_path / "plan.h5", A.Plan)
    z = plan.poses.position[:, 2]
    assert z.max() > 1.85 and z.max() - z.min() > 0.9    # above the stock arm's reach (0.40..1.80 m)
    assert plan.coverage == "3d" and np.all(plan.point_base >= 0) and plan.reachable_fraction == 1.0
    assert plan.base_lift is not None and np.ptp(plan.base_lift) > 0     # the lift moves between base poses
    assert (tmp_path / "plan.png").is_file()
