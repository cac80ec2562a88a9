"""Pictures of strokes and points: size, colours by layer, pen-up moves, axes in mm."""

from __future__ import annotations

import io
import math

import numpy as np
import pytest

from ssk_cli.errors import UsageError

from ssk_cli import render as R
from ssk_cli.artifacts import Points, Strokes
from ssk_cli.render.drawing import figure_size, render_points, render_strokes


def two_layer_strokes():
    segs = [[[0.00, 0.00], [0.01, 0.00], [0.02, 0.00], [0.03, 0.00]],
            [[0.03, 0.00], [0.03, 0.01], [0.03, 0.02], [0.03, 0.03]],
            [[0.05, 0.02], [0.06, 0.04], [0.07, 0.00], [0.08, 0.02]],
            [[0.10, 0.05], [0.10, 0.05], [0.10, 0.05], [0.10, 0.05]]]
    return Strokes(segments=segs, segment_stroke=[0, 0, 1, 2], segment_pressure=np.full((4, 2), 0.5),
                   stroke_layer=[0, 1, 1], layer_color=["#000000", "#ff0000"], width=0.12, height=0.06)


def line_collections(fig):
    from matplotlib.collections import LineCollection

    return [c for c in fig.axes[0].collections if isinstance(c, LineCollection)]


def png_shape(fig, dpi):
    import matplotlib.image as mpimg

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    buf.seek(0)
    return mpimg.imread(buf).shape


def test_strokes_picture_size_title_and_axes_in_mm():
    fig = render_strokes(two_layer_strokes(), unknown_option=3, view=None)
    w, h = figure_size(0.12, 0.06)
    assert tuple(fig.get_size_inches()) == pytest.approx((w, h))
    assert png_shape(fig, 50)[:2] == (round(h * 50), round(w * 50))
    ax = fig.axes[0]
    assert "3 strokes" in ax.get_title() and "4 segments" in ax.get_title()
    assert "120.0 x 60.0 mm" in ax.get_title()
    assert ax.get_xlabel() == "x (mm)"
    lo, hi = ax.get_xlim()
    assert lo <= 0 and hi >= 120 and hi < 130
    assert ax.get_aspect() == 1.0


def test_colours_by_layer_and_pen_up_moves():
    from matplotlib.colors import to_hex

    fig = render_strokes(two_layer_strokes(), pen_up=True)
    drawn, moves = line_collections(fig)
    assert [to_hex(c) for c in drawn.get_colors()] == ["#000000", "#ff0000"]   # the dot is a marker
    segs = moves.get_segments()
    assert len(segs) == 2                                    # 3 strokes → 2 pen-up moves
    np.testing.assert_allclose(segs[0], [[30, 30], [50, 20]], atol=1e-9)
    assert moves.get_linestyle()[0][1] is not None           # dashed
    no_moves = render_strokes(two_layer_strokes(), pen_up=False)
    assert len(line_collections(no_moves)) == 1


def test_points_picture_marks_few_points():
    from ssk_cli.drawing.sample import sample_strokes

    pts = sample_strokes(two_layer_strokes(), max_spacing=0.005)
    fig = render_points(pts)
    ax = fig.axes[0]
    assert f"{len(pts.xy)} points" in ax.get_title()
    offsets = np.vstack([c.get_offsets() for c in ax.collections if hasattr(c, "get_offsets")
                         and c not in line_collections(fig)])
    assert len(offsets) >= len(pts.xy)


def test_dispatch_gives_png_bytes_for_both_kinds():
    strokes = two_layer_strokes()
    assert R.png_bytes(strokes, dpi=40).startswith(b"\x89PNG")
    pts = Points(xy=[[0, 0], [0.01, 0.01]], stroke=[0, 0], pressure=[0.5, 0.5], stroke_layer=[0],
                 layer_color=["#123456"], tolerance=1e-4, max_spacing=5e-3, width=0.01, height=0.01)
    assert R.png_bytes(pts, dpi=40, pen_up=True, view="paper").startswith(b"\x89PNG")
    with pytest.raises(UsageError, match="does not apply"):  # a view points do not have
        R.png_bytes(pts, dpi=40, view="3d")


def test_light_strokes_are_outlined_and_the_legend_names_layers_and_moves():
    from matplotlib.colors import to_hex

    from ssk_cli.render.drawing import OUTLINE_COLOR, luminance

    assert luminance("#ffffff") == pytest.approx(1.0) and luminance("#000000") == 0.0
    assert luminance("#ffff00") > 0.8 > luminance("#ff0000")
    s = two_layer_strokes().replace(layer_color=["#000000", "#ffffff"], layer_name=["ink", "eye"])
    fig = render_strokes(s, pen_up=True)
    outline, drawn, moves = line_collections(fig)
    # the white stroke (the 2nd; the 3rd is a dot) is drawn over a wider dark outline
    assert to_hex(outline.get_colors()[0]) == OUTLINE_COLOR and len(outline.get_segments()) == 1
    assert outline.get_linewidths()[0] > drawn.get_linewidths()[0]
    np.testing.assert_allclose(outline.get_segments()[0], drawn.get_segments()[1])
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    moved = (math.hypot(20, 10) + math.hypot(20, 30)) * 1e-3      # (30,30)→(50,20), (80,20)→(100,50) mm
    assert labels == ["0: ink (#000000), 1 stroke", "1: eye (#ffffff), 2 strokes",
                      f"pen-up moves: 2, {moved:.3f} m"]
