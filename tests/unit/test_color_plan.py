"""Colour planning through plan_cover and the export: a drawing of three interleaved colours
spread over several base poses (synthetic wall and reach, no IK)."""

from __future__ import annotations

import csv
import io
import json

import numpy as np
import pytest

from ssk_cli.plan.cover import plan_cover
from ssk_cli.plan.export_plan import export_plan
from tests.unit.test_cover import grid_drawing, make_poses, make_reach, make_wall

COLOURS = ["#ff0000", "#00ff00", "#0000ff"]


@pytest.fixture(scope="module")
def poses():
    strokes = grid_drawing(cols=9, rows=4)
    p = make_poses(make_wall("wave"), strokes)
    layer = np.arange(len(strokes)) % 3                 # interleaved in the input order
    return p.replace(stroke_layer=layer, layer_color=COLOURS)


def switches(plan) -> int:
    lay = plan.runs_layer()
    return int((lay[1:] != lay[:-1]).sum())


def check_blocks(plan):
    """Every run's layer is its stroke's, and each visit draws one block per colour."""
    stroke_layer = plan.poses.stroke_layer[plan.poses.stroke[plan.sequence[:, 1]]]
    np.testing.assert_array_equal(plan.run_layer, stroke_layer)
    for v in range(len(plan.base_pose)):
        lay = plan.run_layer[plan.sequence[:, 0] == v]
        assert int((lay[1:] != lay[:-1]).sum()) == len(np.unique(lay)) - 1
    assert plan.pen_changes == switches(plan)
    drawn = np.concatenate(plan.runs())
    np.testing.assert_array_equal(np.unique(drawn), np.arange(len(plan.poses.position)))
    assert np.all(plan.point_base >= 0)
    np.testing.assert_array_equal(plan.point_base[plan.sequence[:, 1]], plan.sequence[:, 0])


def test_three_colours_base_major_and_colour_major(poses):
    cheap, _ = plan_cover(poses, make_reach(), coverage="slab", verify_ik=False, seed=1, pen_change_time=0.0)
    dear, _ = plan_cover(poses, make_reach(), coverage="slab", verify_ik=False, seed=1, pen_change_time=600.0)
    bases = len(np.unique(np.round(cheap.base_pose, 9), axis=0))
    assert bases >= 3 and len(cheap.base_pose) == bases and cheap.color_mode == "base-major"
    check_blocks(cheap)
    assert cheap.pen_changes <= 3 * bases - 1
    # with dear pens the base visits each pose once per colour and changes pens twice
    assert dear.color_mode == "colour-major" and dear.pen_changes == 2
    check_blocks(dear)
    assert len(dear.base_pose) > bases
    assert len(np.unique(np.round(dear.base_pose, 9), axis=0)) == bases
    # the price is in the estimate
    assert dear.estimated_time >= 2 * 600.0
    assert cheap.pen_change_time == 0.0 and dear.pen_change_time == 600.0


def test_export_names_each_run_colour_and_the_pen_changes(poses):
    plan, _ = plan_cover(poses, make_reach(), coverage="slab", verify_ik=False, seed=1, pen_change_time=60.0)
    files = export_plan(plan, "dir")
    summary = json.loads(files["plan.json"])
    events = summary["events"]
    assert events[0]["type"] == "pen" and len(events) == plan.pen_changes + 1
    assert summary["pen_changes"] == plan.pen_changes
    for e in events:
        assert e["color"] == COLOURS[int(plan.run_layer[e["before_run"]])]
        assert e["visit"] == plan.sequence[e["before_run"], 0]
    for j in range(len(plan.base_pose)):
        rows = list(csv.reader(io.StringIO(files[f"base_{j:02d}.csv"].decode())))
        assert rows[0][-2:] == ["layer", "color"]
        at = rows[0].index("point")
        point = np.array([int(r[at]) for r in rows[1:]])
        want = [COLOURS[k] for k in plan.poses.stroke_layer[plan.poses.stroke[point]]]
        assert [r[-1] for r in rows[1:]] == want
        js = json.loads(files[f"base_{j:02d}.json"])
        assert [r[-1] for r in js["rows"]] == want


def test_simulated_ink_carries_the_layer_of_its_run(poses):
    """make_run (the assembly of a simulated run) labels each ink sample with the layer of the
    run that drew it; here the 'ink' is put exactly on the planned poses of each run."""
    from ssk_cli.sim.metrics import make_run

    plan, _ = plan_cover(poses, make_reach(), coverage="slab", verify_ik=False, seed=1, pen_change_time=600.0)
    rows = []
    for r, idx in enumerate(plan.runs()):
        for t, i in enumerate(idx):
            rows.append([*plan.poses.position[i], 2.5, float(t), float(r)])
    wall = plan.poses.surface
    run = make_run(plan, rows, [[0.0, 2.5, 1.0, 0.0, 0.0]], wall_vertices=wall.vertices, wall_faces=wall.faces,
                   sim_time=1.0, wall_time=1.0, steps=1, deviation=0.0, controller="impedance", seed=0)
    want = plan.poses.stroke_layer[plan.poses.stroke[run.ink_point]]
    np.testing.assert_array_equal(run.ink_layer, want)
    assert set(run.ink_layer.tolist()) == {0, 1, 2}


def test_plan_picture_draws_runs_in_their_colours_with_a_legend(poses):
    from matplotlib.colors import to_hex

    from ssk_cli.render.plan import render_plan

    plan, _ = plan_cover(poses, make_reach(), coverage="slab", verify_ik=False, seed=1, pen_change_time=600.0)
    fig = render_plan(plan, view="uv", pen_up=True)
    ax = fig.axes[0]
    drawn = [to_hex(line.get_color()) for line in ax.get_lines() if line.get_linestyle() == "-"]
    assert drawn == [COLOURS[k] for k in plan.run_layer]
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    counts = np.bincount(plan.run_layer, minlength=3)
    assert labels[:3] == [f"layer {k} {c}: {counts[k]} runs" for k, c in enumerate(COLOURS)]
    assert labels[3].startswith(f"pen-up moves: {len(plan.sequence) - 1},")
    assert "2 pen changes (colour-major)" in ax.get_title()
    top = render_plan(plan)
    texts = sorted(t.get_text() for t in top.axes[0].texts)
    visits = sorted(",".join(str(k + 1) for k in np.flatnonzero(np.all(np.isclose(plan.base_pose, b), axis=1)))
                    for b in np.unique(np.round(plan.base_pose, 9), axis=0))
    assert texts == visits
