"""de Casteljau sampling: tolerance and spacing bounds, minimal counts, pressure, structure."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ssk_cli.artifacts import Strokes
from ssk_cli.drawing.sample import evaluate, flatness, sample_strokes, subsegment
from ssk_cli.errors import EmptyInputError, UsageError


def make_strokes(segments, segment_stroke=None, pressure=None, stroke_layer=None,
                 layer_color=("#000000",)):
    segments = np.asarray(segments, dtype=float)
    k = len(segments)
    segment_stroke = np.zeros(k, int) if segment_stroke is None else np.asarray(segment_stroke)
    n = int(segment_stroke.max()) + 1 if k else 0
    return Strokes(segments=segments, segment_stroke=segment_stroke,
                   segment_pressure=np.full((k, 2), 0.5) if pressure is None else pressure,
                   stroke_layer=np.zeros(n, int) if stroke_layer is None else stroke_layer,
                   layer_color=list(layer_color), width=0.3, height=0.3)


def circle_segments(radius=0.1, pieces=16, centre=(0.15, 0.15)):
    """A circle as ``pieces`` cubic arcs (relative radial error ≈ 1e-7 for 16 pieces)."""
    step = 2 * math.pi / pieces
    k = 4 / 3 * math.tan(step / 4) * radius
    a0 = np.arange(pieces) * step
    a1 = a0 + step
    p0 = np.column_stack([np.cos(a0), np.sin(a0)]) * radius
    p3 = np.column_stack([np.cos(a1), np.sin(a1)]) * radius
    t0 = np.column_stack([-np.sin(a0), np.cos(a0)])
    t1 = np.column_stack([-np.sin(a1), np.cos(a1)])
    return np.stack([p0, p0 + k * t0, p3 - k * t1, p3], axis=1) + centre


def polyline_distance_to_circle(xy, centre, radius, per_step=20):
    s = np.linspace(0, 1, per_step)[None, :, None]
    dense = xy[:-1, None] + s * (xy[1:, None] - xy[:-1, None])
    return np.abs(np.linalg.norm(dense - centre, axis=2) - radius)


@pytest.mark.parametrize("tolerance", [1e-3, 1e-4, 1e-5])
def test_circle_points_within_tolerance_and_not_oversampled(tolerance):
    radius = 0.1
    pts = sample_strokes(make_strokes(circle_segments(radius)), tolerance=tolerance, max_spacing=1.0)
    err = polyline_distance_to_circle(pts.xy, (0.15, 0.15), radius)
    assert err.max() <= tolerance + 1e-7 * radius
    # the fewest chords of sagitta <= tolerance; halving may at most double it (+ one per piece)
    n_min = 2 * math.pi / (2 * math.acos(1 - tolerance / radius))
    assert len(pts.xy) - 1 <= 2 * n_min + 16
    assert len(pts.xy) - 1 >= n_min
    # closed: the circle's first and last points coincide, one stroke
    np.testing.assert_allclose(pts.xy[0], pts.xy[-1], atol=1e-15)
    assert np.all(pts.stroke == 0)


def test_every_step_within_max_spacing_and_count_near_minimum():
    radius, spacing = 0.1, 3e-3
    pts = sample_strokes(make_strokes(circle_segments(radius)), tolerance=1e-4, max_spacing=spacing)
    steps = np.linalg.norm(np.diff(pts.xy, axis=0), axis=1)
    assert steps.max() <= spacing
    assert len(steps) <= math.ceil(2 * math.pi * radius / spacing) + 16
    assert polyline_distance_to_circle(pts.xy, (0.15, 0.15), radius).max() <= 1e-4


def test_straight_segment_gives_the_minimum_number_of_points():
    line = [[[0, 0], [0.004, 0], [0.008, 0], [0.012, 0]]]
    pts = sample_strokes(make_strokes(line), max_spacing=5e-3)
    assert len(pts.xy) == math.ceil(0.012 / 5e-3) + 1 == 4
    np.testing.assert_allclose(pts.xy[:, 0], [0, 0.004, 0.008, 0.012], atol=1e-12)
    # same line with a non-uniform parameterization: still 4 points, steps within the bound
    uneven = [[[0, 0], [0, 0], [0.012, 0], [0.012, 0]]]
    pts = sample_strokes(make_strokes(uneven), max_spacing=5e-3)
    assert len(pts.xy) == 4
    assert np.diff(pts.xy[:, 0]).max() <= 5e-3
    # short line: just its two ends
    pts = sample_strokes(make_strokes([[[0, 0], [0.001, 0], [0.002, 0], [0.003, 0]]]))
    assert len(pts.xy) == 2


def test_pressure_is_interpolated_along_the_segment():
    line = [[[0, 0], [0.01, 0], [0.02, 0], [0.03, 0]]]           # uniform speed
    pts = sample_strokes(make_strokes(line, pressure=[[0.2, 0.8]]), max_spacing=1e-3)
    np.testing.assert_allclose(pts.pressure, 0.2 + 0.6 * pts.xy[:, 0] / 0.03, atol=1e-9)
    assert pts.pressure[0] == 0.2 and pts.pressure[-1] == 0.8


def test_strokes_and_layers_kept_and_shared_ends_not_duplicated():
    segs = [[[0, 0], [0.01, 0], [0.02, 0], [0.03, 0]],             # stroke 0: an L of two lines
            [[0.03, 0], [0.03, 0.01], [0.03, 0.02], [0.03, 0.03]],
            [[0.1, 0.1], [0.1, 0.1], [0.1, 0.1], [0.1, 0.1]],       # stroke 1: a dot
            [[0.2, 0], [0.21, 0], [0.22, 0], [0.23, 0]]]            # stroke 2
    strokes = make_strokes(segs, segment_stroke=[0, 0, 1, 2], stroke_layer=[1, 0, 1],
                           layer_color=("#000000", "#ff0000"))
    pts = sample_strokes(strokes, max_spacing=1.0)
    np.testing.assert_array_equal(pts.stroke, [0, 0, 0, 1, 2, 2])
    np.testing.assert_allclose(pts.xy[:3], [[0, 0], [0.03, 0], [0.03, 0.03]])
    np.testing.assert_array_equal(pts.stroke_layer, [1, 0, 1])
    assert pts.layer_color == ["#000000", "#ff0000"]
    assert pts.tolerance == 1e-4 and pts.max_spacing == 1.0
    assert (pts.width, pts.height) == (0.3, 0.3)


def test_random_cubics_two_sided_tolerance():
    """Hausdorff bound both ways on wild random cubics (loops, cusps)."""
    rng = np.random.default_rng(7)
    segs = rng.uniform(0, 0.05, size=(30, 4, 2))
    tol = 5e-5
    pts = sample_strokes(make_strokes(segs, segment_stroke=np.arange(30)), tolerance=tol,
                         max_spacing=1.0)
    from scipy.spatial import cKDTree

    for k in range(30):
        poly = pts.xy[pts.stroke == k]
        dense = evaluate(segs[k:k + 1], np.linspace(0, 1, 4001)[None])[0]
        # curve → polyline
        a, b = poly[:-1], poly[1:]
        ab = b - a
        d = dense[:, None] - a[None]
        with np.errstate(invalid="ignore", divide="ignore"):
            t = np.clip(np.nan_to_num(np.einsum("nkj,kj->nk", d, ab) / np.einsum("kj,kj->k", ab, ab)), 0, 1)
        assert np.linalg.norm(d - t[..., None] * ab, axis=2).min(axis=1).max() <= tol
        # polyline → curve (dense spacing adds at most half a dense step)
        s = np.linspace(0, 1, 11)[None, :, None]
        along = (a[:, None] + s * ab[:, None]).reshape(-1, 2)
        gap = np.linalg.norm(np.diff(dense, axis=0), axis=1).max()
        assert cKDTree(dense).query(along)[0].max() <= tol + gap


def test_subsegments_are_exact():
    rng = np.random.default_rng(8)
    seg = rng.normal(size=(5, 4, 2))
    t = np.linspace(0, 1, 7)[None].repeat(5, axis=0)
    a, b = np.full(5, 0.2), np.full(5, 0.7)
    sub = subsegment(seg, a, b)
    np.testing.assert_allclose(evaluate(sub, t), evaluate(seg, 0.2 + 0.5 * t), atol=1e-12)


def _hausdorff_to_chord(seg, n=20001):
    curve = evaluate(seg[None], np.linspace(0, 1, n)[None])[0]
    a, b = seg[0], seg[3]
    ab = b - a
    t = np.clip((curve - a) @ ab / (ab @ ab), 0, 1)
    return np.linalg.norm(curve - a - t[:, None] * ab, axis=1).max()


def test_flatness_is_the_exact_distance_to_the_chord():
    # an S-curve: the largest offset is where d(t) peaks, not at a control point
    s_curve = np.array([[0, 0], [1, 0.5], [2, -0.25], [3, 0]], dtype=float)
    t = np.linspace(0, 1, 200001)
    offset = np.abs(3 * t * (1 - t) * ((1 - t) * 0.5 + t * -0.25)).max()
    assert flatness(s_curve[None])[0] == pytest.approx(offset, rel=1e-6)
    assert flatness(s_curve[None])[0] < 0.5          # below the control-point bound
    # a piece that bulges back past its start: the overshoot counts
    hook = np.array([[0, 0], [-2, 0], [1, 0], [1, 0]], dtype=float)
    assert flatness(hook[None])[0] >= _hausdorff_to_chord(hook) - 1e-9
    # straight but unevenly parameterized: flat
    uneven = np.array([[0, 0], [0, 0], [3, 0], [3, 0]], dtype=float)
    assert flatness(uneven[None])[0] == 0.0
    rng = np.random.default_rng(9)
    for seg in rng.normal(size=(20, 4, 2)):
        assert flatness(seg[None])[0] >= _hausdorff_to_chord(seg) - 1e-9


@pytest.mark.parametrize("option", ["tolerance", "max_spacing"])
@pytest.mark.parametrize("value", [0.0, -1e-3, float("nan"), float("inf")])
def test_bad_options(option, value):
    with pytest.raises(UsageError, match=f"`{option}`"):
        sample_strokes(make_strokes(circle_segments()), **{option: value})


def test_no_segments():
    empty = Strokes(segments=np.zeros((0, 4, 2)), segment_stroke=np.zeros(0, int),
                    segment_pressure=np.zeros((0, 2)), stroke_layer=np.zeros(0, int),
                    layer_color=["#000000"], width=0.1, height=0.1)
    with pytest.raises(EmptyInputError):
        sample_strokes(empty)
