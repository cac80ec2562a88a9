"""Raster styles against independent truths: analytic tones and shapes, a second renderer's
coverage, tour bounds (greedy tour, minimum spanning tree)."""

from __future__ import annotations

import numpy as np
import pytest

from ssk_cli import artifacts as A
from ssk_cli.drawing.raster import draw_tone, read_raster
from ssk_cli.drawing.raster.decode import decode, luminance
from ssk_cli.drawing.raster.fidelity import render_reflectance, tone_fidelity
from ssk_cli.drawing.raster.paths import ink_length, to_strokes
from ssk_cli.drawing.raster.tone import ToneMap
from ssk_cli.drawing.raster.tour import mst_length, order_items, path_length
from tests import raster_images as R

PEN = 0.002


def flat(d: float, size: float = 0.2) -> ToneMap:
    return ToneMap(np.full((100, 100), d, np.float32), size, size)


def coverage(polylines, size, pen=PEN) -> float:
    """Ink coverage of the polylines drawn at the pen width by PIL, fraction of the square."""
    reflect, _ = render_reflectance(to_strokes([("#000000", polylines)], size, size), pen, cell=pen / 8)
    return float(1.0 - reflect.mean())


@pytest.mark.parametrize("style", ["hatch", "flow", "stipple-tsp"])
def test_ink_coverage_tracks_darkness_monotonically(style):
    """A flat tone d is covered by about d of ink (the styles' density laws), and more darkness
    always means more coverage."""
    tones = [0.1, 0.3, 0.5, 0.7, 0.9]
    got = [coverage(draw_tone(style, flat(d), PEN), 0.2) for d in tones]
    assert np.all(np.diff(got) > 0.05), got
    tol = 0.09 if style == "stipple-tsp" else 0.03  # the tour's lines touch in dark tones
    assert np.max(np.abs(np.array(got) - tones)) < tol, got


def test_hatch_on_a_gradient_image_darkens_left_to_right():
    """Through the whole reader: a ramp image's hatch coverage, measured in eight vertical bands,
    rises monotonically and stays within 0.06 of each band's darkness."""
    image = R.gradient(400, 100)
    data = R.png_bytes(image)
    strokes, _ = read_raster("ramp.png", data, style="hatch", width=0.4, pen_width=PEN)
    reflect, _ = render_reflectance(strokes, PEN, cell=PEN / 8)
    bands = np.array_split(1.0 - reflect, 8, axis=1)
    got = np.array([b.mean() for b in bands])
    want = (np.arange(8) + 0.5) / 8
    assert np.all(np.diff(got) > 0), got
    assert np.max(np.abs(got - want)) < 0.06, got


def test_density_follows_the_pen_width_on_the_wall_not_the_image():
    """A 3 m mural and a 20 cm print of the same image: lines of the same tone are the same
    distance apart in metres (ink per square metre equal), not 15x wider apart on the mural."""
    data = R.png_bytes(R.gradient(120, 60, steps=4))
    small, _ = read_raster("g.png", data, style="hatch", width=0.2, pen_width=PEN)
    big, _ = read_raster("g.png", data, style="hatch", width=3.0, pen_width=PEN)

    def ink_per_area(s):
        return ink_length([seg[[0, 3]] for seg in s.segments]) / (s.width * s.height)

    assert ink_per_area(big) == pytest.approx(ink_per_area(small), rel=0.05)
    assert big.n_strokes > 10 * small.n_strokes


def test_contours_of_a_disc_lie_on_its_circle():
    """Every vertex of the contours of a black disc lies within a pen width of the circle."""
    img = R.disc(300, 200, centre=(150.0, 100.0), radius=60.0)
    strokes, _ = read_raster("disc.png", R.png_bytes(img), style="contours", width=0.3, pen_width=PEN)
    scale = 0.3 / 300
    centre = np.array([150.0 * scale, strokes.height - 100.0 * scale])
    pts = strokes.segments[:, [0, 3]].reshape(-1, 2)
    radius = np.linalg.norm(pts - centre, axis=1)
    assert np.max(np.abs(radius - 60 * scale)) < PEN
    assert strokes.n_strokes <= 4                    # one closed outline per level, no noise
    # and the outline goes all the way round
    angles = np.arctan2(*(pts - centre).T[::-1])
    assert np.histogram(angles, bins=36, range=(-np.pi, np.pi))[0].min() > 0


def test_stipple_tour_visits_every_dot_once_and_beats_greedy():
    rng = np.random.default_rng(7)
    pts = rng.random((3000, 2)) * 0.5
    ends = np.stack([pts, pts], axis=1)
    order, flip = order_items(ends, points=True)
    assert sorted(order.tolist()) == list(range(len(pts)))
    g_order, g_flip = order_items(ends, points=True, greedy_only=True)
    tour, greedy, mst = path_length(ends, order, flip), path_length(ends, g_order, g_flip), mst_length(pts)
    assert mst <= tour <= greedy
    assert tour < 0.92 * greedy                       # 2-opt + Or-opt do real work
    assert tour / mst < 1.3                           # the stated bound: within 1.3 x a lower bound


def test_tour_of_a_known_optimum():
    """Points on a circle: the optimal tour is the polygon (length 2πr·sinc); 2-opt finds it
    from a shuffled order."""
    t = np.random.default_rng(3).permutation(np.linspace(0, 2 * np.pi, 200, endpoint=False))
    pts = np.column_stack([1 + np.cos(t), 1 + np.sin(t)])
    order, flip = order_items(np.stack([pts, pts], 1), points=True)
    path = pts[order]
    closed = np.linalg.norm(np.diff(np.vstack([path, path[:1]]), axis=0), axis=1).sum()
    assert closed == pytest.approx(200 * 2 * np.sin(np.pi / 200), rel=1e-9)


def test_stroke_order_flips_strokes_and_beats_greedy():
    rng = np.random.default_rng(1)
    a = rng.random((800, 2))
    b = a + rng.normal(0, 0.02, (800, 2))
    ends = np.stack([a, b], 1)
    order, flip = order_items(ends)
    g = order_items(ends, greedy_only=True)
    assert sorted(order.tolist()) == list(range(800)) and flip.any()
    assert path_length(ends, order, flip) < 0.95 * path_length(ends, *g)


def test_stipple_dots_follow_darkness_squared():
    """Dots per area ∝ d² (the tour's ink per area ∝ d): a tone twice as dark holds ~4x the dots."""
    from ssk_cli.drawing.raster.stipple import stipple_points

    d = np.full((100, 200), 0.25, np.float32)
    d[:, 100:] = 0.5
    pts = stipple_points(ToneMap(d, 0.4, 0.2), PEN, seed=1)
    left, right = np.sum(pts[:, 0] < 0.2), np.sum(pts[:, 0] >= 0.2)
    assert 3.0 < right / left < 5.0


def test_flow_lines_follow_rings_and_keep_apart():
    """Concentric rings: flow lines run along them (tangent ⟂ radius) and stay at least the
    test distance apart."""
    yy, xx = np.mgrid[0:200, 0:200]
    r = np.hypot(xx - 100, yy - 100)
    d = (0.5 + 0.4 * np.sin(r / 6.0)).astype(np.float32)
    lines = draw_tone("flow", ToneMap(d, 0.2, 0.2), PEN)
    assert len(lines) > 5
    cos = []
    for line in lines:
        mid = 0.5 * (line[1:] + line[:-1])
        step = np.diff(line, axis=0)
        radial = mid - 0.1
        ok = np.linalg.norm(radial, axis=1) > 0.02
        c = np.abs(np.sum(step * radial, 1)) / (np.linalg.norm(step, axis=1) * np.linalg.norm(radial, axis=1) + 1e-12)
        cos.append(c[ok])
    assert np.median(np.concatenate(cos)) < 0.2       # mostly tangential
    from scipy.spatial import cKDTree

    pts = np.concatenate(lines)
    owner = np.concatenate([np.full(len(p), i) for i, p in enumerate(lines)])
    pairs = cKDTree(pts).query_pairs(0.4 * PEN / 0.9, output_type="ndarray")
    assert np.all(owner[pairs[:, 0]] == owner[pairs[:, 1]])


def test_colors_make_one_layer_per_pen_in_its_colour():
    data = R.png_bytes(R.scene())
    strokes, report = read_raster("scene.png", data, style="hatch", width=0.3, colors=4, seed=2)
    assert len(strokes.layer_color) == len(report.colors) >= 3
    rgb = np.array([[int(c[i:i + 2], 16) for i in (1, 3, 5)] for c in strokes.layer_color])
    assert np.any(rgb[:, 2] > rgb[:, 0] + 40)          # a sky-blue pen
    assert np.any(rgb[:, 1] > rgb[:, 2] + 20)          # a green pen
    again, _ = read_raster("scene.png", data, style="hatch", width=0.3, colors=4, seed=2)
    assert np.array_equal(again.segments, strokes.segments)


@pytest.mark.parametrize("style,threshold", [("hatch", 0.5), ("stipple-tsp", 0.5), ("flow", 0.45)])
def test_tone_fidelity_of_the_portrait(style, threshold):
    """SSIM seen from 20 m (1 arcmin = 5.8 mm) above what was measured minus a margin
    (hatch 0.77 — 0.56 before its bands of even line families —, stipple 0.59, flow 0.51 at 0.3 m
    wide), and the mean tone error under 0.08 (measured 0.033, 0.047, 0.073)."""
    data = R.png_bytes(R.portrait(150, 200))
    strokes, _ = read_raster("face.png", data, style=style, width=0.3, pen_width=PEN)
    fid = tone_fidelity(strokes, luminance(decode("face.png", data).rgb), PEN)
    assert fid.ssim > threshold, fid
    assert fid.tone_error < 0.08, fid


def test_fidelity_tells_a_good_drawing_from_a_wrong_one():
    """The measure itself: the picture's own hatch scores far above the same hatch of the
    picture upside down."""
    data = R.png_bytes(R.portrait(150, 200))
    strokes, _ = read_raster("face.png", data, style="hatch", width=0.3)
    lum = luminance(decode("face.png", data).rgb)
    right = tone_fidelity(strokes, lum, PEN)
    wrong = tone_fidelity(strokes, lum[::-1], PEN)
    assert right.ssim > wrong.ssim + 0.15 and right.tone_error < wrong.tone_error


def test_strokes_are_ordered_and_valid():
    data = R.png_bytes(R.text())
    strokes, report = read_raster("text.png", data, style="contours", width=0.4)
    assert strokes.source == "raster" and strokes.layer_color == ["#000000"]
    A.from_bytes(A.to_bytes(strokes)).validate()
    assert report.ink_length > 0 and 0 < report.pen_up < 0.4 * 20


def test_hatch_bands_are_evenly_spaced_lines():
    """A flat tone on a ladder step (½: one family, every second line) is lines at 45° exactly
    two pen widths apart, none shorter than the square is across at its corners."""
    lines = draw_tone("hatch", flat(0.5), PEN)
    seg = np.array([np.asarray(p)[[0, -1]] for p in lines])
    d = seg[:, 1] - seg[:, 0]
    assert np.allclose(np.abs(d[:, 0]), np.abs(d[:, 1]), atol=1e-9)          # 45°
    v = np.array([-1.0, 1.0]) / np.sqrt(2.0)
    offsets = np.unique(np.round(seg.mean(axis=1) @ v / PEN, 6))
    assert np.allclose(np.diff(offsets), 2.0)


def test_light_tones_are_evenly_spread_dashes():
    """Below ⅓ the hatch is dashes one pen width long, as many as the tone's ink area over a
    dash's area (p² (1 + π/4)), spread evenly: the nearest-neighbour distances vary far less
    than those of as many random points (blue noise, not clumps)."""
    from scipy.spatial import cKDTree

    d, size = 0.15, 0.2
    lines = draw_tone("hatch", flat(d, size), PEN)
    seg = np.array([np.asarray(p)[[0, -1]] for p in lines])
    assert np.allclose(np.linalg.norm(seg[:, 1] - seg[:, 0], axis=1), PEN, atol=1e-6)
    assert len(seg) == pytest.approx(d * size ** 2 / (PEN ** 2 * (1 + np.pi / 4)), rel=0.05)
    centres = seg.mean(axis=1)
    random = np.random.default_rng(0).random(centres.shape) * size

    def spread(points):
        nn = cKDTree(points).query(points, k=2)[0][:, 1]
        return nn.std() / nn.mean()

    assert spread(centres) < 0.5 * spread(random), (spread(centres), spread(random))


def test_error_diffusion_keeps_the_counts():
    """The dashes' start: Floyd–Steinberg puts ∑q points in any large block, within what its
    border carries (the whole grid loses at most ½ a point per cell of the sides and the bottom
    row, the error diffused off the grid)."""
    from ssk_cli.drawing.raster._dash_kernels import diffuse

    q = np.random.default_rng(1).random((200, 300)) * 0.3
    on = diffuse(q)
    assert abs(on.sum() - q.sum()) < min(0.5 * (2 * 200 + 300), 0.01 * q.sum())
    for block in (np.s_[:100, :150], np.s_[100:, 150:], np.s_[50:150, 100:250]):
        assert abs(on[block].sum() - q[block].sum()) < 0.1 * q[block].sum()
