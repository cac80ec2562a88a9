"""The viewer's scene parts, against geometry worked out by hand."""

from __future__ import annotations

import math

import numpy as np

from ssk_cli import artifacts as A
from ssk_cli.view import scene as S
from ssk_cli.view.kinds import scene_plan
from tests.golden.pipeline import GOLDEN


def _grid(n: int, side: float = 1.0):
    """A flat n x n-cell square of ``side`` m in the plane x = 0.3, two triangles per cell."""
    t = np.linspace(0.0, side, n + 1)
    yy, zz = np.meshgrid(t, t, indexing="ij")
    v = np.column_stack([np.full(yy.size, 0.3), yy.ravel(), zz.ravel()])
    idx = np.arange(v.shape[0]).reshape(n + 1, n + 1)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
    return v, np.vstack([np.column_stack([a, b, c]), np.column_stack([a, c, d])])


def _area(v, f):
    return 0.5 * np.linalg.norm(np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]]), axis=1)


def test_decimate_keeps_the_shape_within_the_face_budget():
    v, f = _grid(200)                              # 80,000 triangles of a 1 m² square
    dv, df = S.decimate(v, f, max_faces=5000)
    assert 1000 < len(df) <= 5000
    assert abs(_area(dv, df).sum() - 1.0) < 0.03     # the square is still (almost) the whole square
    assert np.allclose(dv[np.unique(df), 0], 0.3)  # still flat
    normals = np.cross(dv[df[:, 1]] - dv[df[:, 0]], dv[df[:, 2]] - dv[df[:, 0]])
    assert np.all(normals[:, 0] > 0)               # orientation kept (the grid faces +x)
    same_v, same_f = S.decimate(v, f, max_faces=len(f))
    assert same_f is not None and len(same_f) == len(f) and np.array_equal(same_v, v)


def test_polylines_put_one_gap_between_lines():
    pts = np.arange(30, dtype=float).reshape(10, 3)
    out = S.polylines(pts, [(0, 2), (5, 6)])
    assert out.shape == (3 + 1 + 2 + 1, 3)
    assert np.array_equal(out[:3], pts[:3]) and np.isnan(out[3]).all() and np.array_equal(out[4:6], pts[5:7])
    trace = S.line_trace(out, "x", "#000000")
    assert trace["x"][3] is None and trace["x"][4] == 15.0


def test_base_footprint_is_the_rotated_rectangle():
    yaw = math.radians(30.0)
    traces = S.base_traces(1, (2.0, -1.0, yaw), footprint=(0.96, 0.79), color="#ff7f0e", lift=0.25, mount=0.66,
                           coverage=(0.5, 0.8, 1.0), runs=3)
    outline = np.column_stack([traces[0]["x"][:5], traces[0]["y"][:5]]).astype(float)
    c, s = math.cos(yaw), math.sin(yaw)
    front_left = (2.0 + 0.48 * c - 0.395 * s, -1.0 + 0.48 * s + 0.395 * c)
    assert np.allclose(outline[0], front_left, atol=1e-4)
    sides = np.linalg.norm(np.diff(outline, axis=0), axis=1)
    assert np.allclose(sorted(sides), [0.79, 0.79, 0.96, 0.96], atol=1e-4)
    assert max(traces[0]["z"][k] for k in range(len(traces[0]["z"])) if traces[0]["z"][k] is not None) == \
        round(0.66 + 0.25, 4)                       # the mast reaches the mount raised by the lift
    ring = np.column_stack([traces[1]["x"], traces[1]["y"]]).astype(float)
    centre = (2.0 + 0.5 * c, -1.0 + 0.5 * s)
    assert np.allclose(np.linalg.norm(ring - centre, axis=1), 0.8, atol=2e-4)
    assert {t["legendgroup"] for t in traces} == {"base1"}       # one legend entry shows/hides them all
    assert traces[0]["name"] == "base 2, lift 0.25 m: 3 runs" and "(lift 0.25 m)" in traces[-1]["text"][0]


def test_ink_above_the_fixed_range_is_its_own_trace():
    ink = np.zeros((6, 3))
    force = np.array([0.5, 2.0, 4.9, 5.1, 9.4, 2.5])
    lo, hi = S.force_range(force, target=2.5)
    assert (lo, hi) == (0.0, 5.0)
    inside, over = S.ink_traces(ink, force, (lo, hi))
    assert inside["marker"]["color"] == [0.5, 2.0, 4.9, 2.5] and inside["marker"]["cmax"] == 5.0
    assert len(over["x"]) == 2 and "above 5 N" in over["name"]
    assert S.force_range(np.linspace(0, 3.2, 1000), target=0.0) == (0.0, 3.5)


def test_plan_scene_has_a_legend_entry_per_layer_and_base():
    plan = A.load(GOLDEN / "plan.h5")
    title, traces, toward = scene_plan(plan)
    names = [t["name"] for t in traces if t.get("showlegend", True)]
    layers = {int(plan.poses.stroke_layer[s]) for s in np.unique(plan.poses.stroke)}
    assert sum(n.startswith("layer ") for n in names) == len(layers)
    assert sum(n.startswith("base ") for n in names) == len(plan.base_pose)
    drawn = sum(len([x for x in t["x"] if x is not None]) for t in traces if t["name"].startswith("layer "))
    assert drawn == sum(int(r[2] - r[1] + 1) for r in plan.sequence)   # every planned point, once
    assert "base visit" in title and np.dot(toward, plan.poses.normal.mean(axis=0)) > 0
