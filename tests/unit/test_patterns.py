"""Table III test drawings: analytic invariants of the curves and the SVG they are written as."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from ssk_cli.drawing import patterns as P
from ssk_cli.errors import UsageError

SVG_NS = "{http://www.w3.org/2000/svg}"


def steps(line):
    return np.linalg.norm(np.diff(line, axis=0), axis=1)


@pytest.mark.parametrize("order", [1, 2, 3, 5])
def test_hilbert_cells_visit_every_cell_once_with_unit_steps(order):
    cells = P.hilbert_cells(order)
    assert len(cells) == 4 ** order
    assert len(np.unique(cells, axis=0)) == 4 ** order
    assert cells.min() == 0 and cells.max() == 2 ** order - 1
    np.testing.assert_array_equal(np.abs(np.diff(cells, axis=0)).sum(axis=1), 1)
    np.testing.assert_array_equal(cells[0], [0, 0])
    np.testing.assert_array_equal(cells[-1], [2 ** order - 1, 0])


def test_hilbert_pattern_fills_its_square():
    (curve,), (w, h) = P.pattern_polylines("hilbert", size=(0.2, 0.1), order=4)
    assert (w, h) == (0.2, 0.1)
    cell = 0.1 / 16
    np.testing.assert_allclose(steps(curve), cell)
    # cell centres of the centred 0.1 m square
    np.testing.assert_allclose((curve - [0.05, 0.0]) / cell % 1, 0.5, atol=1e-9)
    assert curve[:, 0].min() == pytest.approx(0.05 + cell / 2)
    assert curve[:, 0].max() == pytest.approx(0.15 - cell / 2)


@pytest.mark.parametrize("order", [1, 2, 4, 7])
def test_arrowhead_has_3_to_the_n_equal_steps_and_60_degree_turns(order):
    verts = P.arrowhead_vertices(order)
    assert len(verts) - 1 == 3 ** order
    np.testing.assert_allclose(steps(verts), 1.0, atol=1e-9)
    np.testing.assert_allclose(verts[-1] - verts[0], [2 ** order, 0], atol=1e-9)
    d = np.diff(verts, axis=0)
    turn = np.degrees(np.arctan2(d[1:, 1], d[1:, 0]) - np.arctan2(d[:-1, 1], d[:-1, 0]))
    turn = (turn + 180) % 360 - 180
    np.testing.assert_allclose(np.abs(turn), 60, atol=1e-6)
    # inside the equilateral triangle on the base
    x, y = verts[:, 0], verts[:, 1]
    s = 2 ** order
    assert y.min() >= -1e-9
    assert np.all(y <= math.sqrt(3) * np.minimum(x, s - x) + 1e-9)


def test_arrowhead_pattern_defaults_follow_table_iii():
    lines, (w, h) = P.pattern_polylines("arrowhead")
    assert (w, h) == (0.432, 0.216)
    assert len(lines) == 12
    allv = np.vstack(lines)
    assert allv.min() >= -1e-12 and allv[:, 0].max() <= w and allv[:, 1].max() <= h
    # strokes join end to start: one curve cut into 12 pen strokes
    for a, b in zip(lines[:-1], lines[1:]):
        np.testing.assert_array_equal(a[-1], b[0])
    assert sum(len(ln) - 1 for ln in lines) == 3 ** 7
    side = np.linalg.norm(lines[-1][-1] - lines[0][0])
    assert side == pytest.approx(0.216 * 2 / math.sqrt(3))


@pytest.mark.parametrize("order", [0, 1, 2, 3, 5])
def test_koch_perimeter_is_3s_times_four_thirds_to_the_n(order):
    lines, _ = P.pattern_polylines("snowflake", size=(0.3, 0.3), order=order)
    loop = np.vstack([lines[0]] + [ln[1:] for ln in lines[1:]])
    np.testing.assert_allclose(loop[0], loop[-1], atol=1e-12)           # closed
    side = np.linalg.norm(loop[4 ** order] - loop[0])                   # order-0 triangle
    np.testing.assert_allclose(np.linalg.norm(loop[2 * 4 ** order] - loop[4 ** order]), side)
    assert len(loop) - 1 == 3 * 4 ** order
    assert steps(loop).sum() == pytest.approx(3 * side * (4 / 3) ** order, rel=1e-9)
    np.testing.assert_allclose(steps(loop), side / 3 ** order, rtol=1e-9)
    assert len(lines) == (3 if order == 0 else 12)


def test_snowflake_fits_table_iii_canvas():
    lines, (w, h) = P.pattern_polylines("snowflake")
    allv = np.vstack(lines)
    assert (w, h) == (0.384, 0.192)
    assert allv[:, 1].min() == pytest.approx(0.0, abs=1e-12)
    assert allv[:, 1].max() == pytest.approx(0.192)
    assert allv[:, 0].min() > 0 and allv[:, 0].max() < w


def test_grid_lines_and_curve():
    lines, (w, h) = P.pattern_polylines("grid")
    assert (w, h) == (0.384, 0.216)
    assert len(lines) == 57 + 33 + 1
    cell = 0.216 / 32
    grid, curve = lines[:-1], lines[-1]
    assert len(curve) == 4 ** 5
    for ln in grid:
        assert len(ln) == 2
        horizontal = ln[0, 1] == ln[1, 1]
        fixed = ln[0, 1] if horizontal else ln[0, 0]
        offset = 0.0 if horizontal else 0.084
        assert ((fixed - offset) / cell) == pytest.approx(round((fixed - offset) / cell), abs=1e-9)
    allv = np.vstack(lines)
    assert allv.min() >= -1e-12 and allv[:, 0].max() <= w + 1e-12 and allv[:, 1].max() <= h + 1e-12
    # the curve runs through cell centres: half a cell from the nearest grid line
    np.testing.assert_allclose((curve - [0.084, 0.0]) / cell % 1, 0.5, atol=1e-9)


def test_svg_text_is_millimetres_black_no_fill():
    text = P.make_pattern("snowflake", size=(0.1, 0.05), order=2)
    root = ET.fromstring(text)
    assert root.get("width") == "100mm" and root.get("height") == "50mm"
    assert root.get("viewBox") == "0 0 100 50"
    group = root.find(f"{SVG_NS}g")
    assert group.get("fill") == "none" and group.get("stroke") == "#000000"
    paths = group.findall(f"{SVG_NS}path")
    assert len(paths) == 12
    # first vertex of the first stroke, with y flipped to SVG's y down
    lines, _ = P.pattern_polylines("snowflake", size=(0.1, 0.05), order=2)
    x, y = map(float, paths[0].get("d")[1:].split(" ")[0].split(","))
    assert (x, y) == pytest.approx((lines[0][0, 0] * 1e3, 50 - lines[0][0, 1] * 1e3), abs=1e-4)
    assert P.make_pattern("snowflake", size=(0.1, 0.05), order=2) == text   # deterministic


def test_svg_round_trip_through_the_parser():
    svg = pytest.importorskip("ssk_cli.drawing.svg", reason="the SVG reader is not in this build")
    lines, (w, h) = P.pattern_polylines("arrowhead", size=(0.2, 0.1), order=3)
    strokes = svg.svg_to_strokes(P.make_pattern("arrowhead", size=(0.2, 0.1), order=3).encode())
    assert strokes.n_strokes == len(lines)
    assert strokes.width == pytest.approx(w) and strokes.height == pytest.approx(h)
    starts = strokes.segments[:, 0]
    want = np.vstack([ln[:-1] for ln in lines])
    np.testing.assert_allclose(starts, want, atol=1e-7)      # 0.1 µm: the SVG's 4 decimals in mm


@pytest.mark.parametrize("kwargs, fragment", [
    ({"kind": "spiral"}, "unknown pattern"),
    ({"kind": "grid", "order": 0}, "`order`"),
    ({"kind": "snowflake", "order": 99}, "`order`"),
    ({"kind": "hilbert", "order": 2.5}, "`order`"),
    ({"kind": "grid", "size": (0.1, -0.1)}, "size"),
    ({"kind": "grid", "size": (0.1, float("nan"))}, "size"),
])
def test_bad_requests(kwargs, fragment):
    kind = kwargs.pop("kind")
    with pytest.raises(UsageError, match=fragment):
        P.make_pattern(kind, **kwargs)
