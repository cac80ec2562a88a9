"""What the pictures promise: every mark in the legend, fixed colour ranges with an overflow
mark, force smoothed into percentile bands, upright labels, visible light strokes."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402

from ssk_cli import artifacts as A  # noqa: E402
from ssk_cli import render as R  # noqa: E402
from ssk_cli.render.run import force_bands  # noqa: E402
from ssk_cli.render.style import is_light, plural  # noqa: E402
from tests.golden.pipeline import GOLDEN  # noqa: E402


def test_force_bands_are_the_percentiles_of_each_window():
    rng = np.random.default_rng(1)
    t = np.arange(0.0, 3.0, 0.001)                      # 1 kHz for 3 s ...
    f = 2.5 + rng.normal(0.0, 0.5, len(t))
    keep = (t < 1.0) | (t >= 2.0)                       # ... with the pen lifted from 1 s to 2 s
    mid, lo, med, hi = force_bands(t[keep], f[keep], window=0.5)
    assert np.allclose(mid, [0.25, 0.75, 1.25, 1.75, 2.25, 2.75])
    first = (t >= 0) & (t < 0.5)
    assert np.allclose([lo[0], med[0], hi[0]], np.percentile(f[first], [5, 50, 95]))
    assert np.isnan(med[2]) and np.isnan(med[3])        # no samples: a gap, not a made-up value
    assert np.all(hi[~np.isnan(hi)] - lo[~np.isnan(lo)] < 2.0)   # the band is ±1.64 σ, not the raw spread


def _legend_texts(fig):
    return [t.get_text() for ax in fig.axes if ax.get_legend() for t in ax.get_legend().get_texts()]


def test_run_picture_states_its_force_range_and_marks_overflow():
    run = A.load(GOLDEN / "run.h5")
    layers = sorted(set(run.ink_layer.tolist()))
    assert len(layers) > 1                                           # the golden run draws in colours:
    by_layer = R.figure(run)                                         # ink in its layer's colour, no bar
    assert not [ax for ax in by_layer.axes if "pen force" in ax.get_ylabel()]
    assert [t.split(":")[0] for t in _legend_texts(by_layer) if t.startswith("layer ")] == [
        f"layer {k} {run.plan.poses.layer_color[k]}" for k in layers]
    run.ink_layer = np.zeros_like(run.ink_layer)                     # one colour: ink coloured by force
    fig = R.figure(run)
    bar = [ax for ax in fig.axes if "pen force" in ax.get_ylabel()]
    assert bar, "no force colour bar"
    top = 2.0 * run.force_target
    assert f"fixed range 0–{top:g} N" in bar[0].get_ylabel()
    over = run.force_max > top
    assert ("magenta" in bar[0].get_ylabel()) == over and ("above it" in bar[0].get_ylabel()) == over
    texts = _legend_texts(fig)
    assert any("coloured by pen force" in t for t in texts) and any("not inked" in t for t in texts)
    z = fig.axes[0].zaxis.label
    assert z.get_text() == "z (m)" and z.get_rotation() == 90      # upright, never mirrored


def test_force_over_time_is_smoothed_unless_raw_is_asked():
    run = A.load(GOLDEN / "run.h5")
    smooth, raw = R.figure(run, view="force"), R.figure(run, view="force", raw=True)
    assert any("p5–p95" in t for t in _legend_texts(smooth)) and any(t == "median" for t in _legend_texts(smooth))
    assert any("every control step" in t for t in _legend_texts(raw))
    n_raw = sum(len(line.get_xdata()) for line in raw.axes[0].get_lines())
    n_smooth = sum(len(line.get_xdata()) for line in smooth.axes[0].get_lines())
    assert n_smooth < n_raw / 10


def test_every_layer_and_the_pen_up_moves_are_in_the_legend():
    strokes = A.load(GOLDEN / "strokes.h5")
    used = sorted(set(strokes.stroke_layer.tolist()))
    texts = _legend_texts(R.figure(strokes, pen_up=True))
    counts = np.bincount(strokes.stroke_layer)
    assert [t for t in texts if t.startswith("layer ")] == [
        f"layer {k} {strokes.layer_color[k]}: {plural(int(counts[k]), 'stroke')}" for k in used]
    assert any(t.startswith("pen-up moves: ") and t.endswith(" m") for t in texts)
    assert not any(t.startswith("pen-up moves") for t in _legend_texts(R.figure(strokes)))


def test_plan_legend_names_every_kind_of_mark():
    plan = A.load(GOLDEN / "plan.h5")
    texts = " | ".join(_legend_texts(R.figure(plan)))
    for mark in ("wall seen from above", "base 1", "coverage circle C", "base circle B", "heading", "visit order"):
        assert mark in texts, (mark, texts)
    title = R.figure(plan).axes[0].get_title()
    assert "universe" not in title and title.startswith("Plan: ")


def test_light_strokes_get_an_outline():
    assert is_light("#ffffff") and is_light("#ffff00") and not is_light("#000000") and not is_light("#1f77b4")
    strokes = A.load(GOLDEN / "strokes.h5")
    strokes.layer_color = ["#ffffff"] * len(strokes.layer_color)
    fig = R.figure(strokes)
    from matplotlib.collections import LineCollection

    lines = [c for c in fig.axes[0].collections if isinstance(c, LineCollection)]
    assert lines and lines[0].get_path_effects(), "white strokes would vanish on the white page"


def test_plural():
    assert plural(1, "layer") == "1 layer" and plural(3, "layer") == "3 layers" and plural(0, "run") == "0 runs"
