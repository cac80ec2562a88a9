"""Ordinary input that gave a traceback, garbage or a terminal escape (issue 27, classes 2-5):
each case of corpus.ORDINARY is one clear line (or exit 0 where it is valid), and the fixes
are checked against an independent truth."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

from ssk_cli import artifacts as A

from . import corpus
from .conftest import GOLDEN, one_line


@pytest.fixture(scope="module")
def ordinary(tmp_path_factory):
    from tests.cli.test_sweep import Ssk

    folder = tmp_path_factory.mktemp("ordinary")
    corpus.write_ordinary(folder, Ssk(folder))
    return folder


@pytest.mark.parametrize("name, argv, fragment", corpus.ORDINARY, ids=[c[0] for c in corpus.ORDINARY])
def test_ordinary_input_gets_one_line_or_a_valid_result(name, argv, fragment, ordinary, ssk):
    proc = ssk(*[a.replace("{d}", str(ordinary)).replace("{g}", str(GOLDEN)) for a in argv])
    if fragment is None:
        err = proc.stderr.decode()
        assert proc.returncode == 0 and "error" not in err, err
        return
    line = one_line(proc, fragment)
    assert "internal error" not in line


def test_corpus_size():
    assert len(corpus.ORDINARY) >= 14


# ---- a pen tap (a one-point pen-down run) ------------------------------------------------
def test_stroke_targets_of_a_tap_hold_the_point_pressed_along_its_normal():
    from ssk_cli.sim.run import stroke_targets

    p, n, q = np.array([[0.1, -0.2, 1.0]]), np.array([[0.0, -1.0, 0.0]]), np.array([[0.0, 0.0, 0.0, 1.0]])
    x_d, v_d, R_d, s, idx = stroke_targets(p, n, q, offset=0.08, speed=0.05, dt=1e-3)
    assert len(x_d) >= 1
    np.testing.assert_allclose(x_d, np.repeat(p - 0.08 * n, len(x_d), axis=0), atol=1e-12)  # Eq. 7: x - offset n
    np.testing.assert_allclose(v_d, 0.0, atol=1e-12)
    assert np.all(idx == 0) and np.all(s == 0)


@pytest.mark.slow  # a physics run (~30 s on the shared machine)
def test_simulate_draws_a_pen_tap(tmp_path, ssk):
    (tmp_path / "tap.json").write_bytes(corpus.tap_pen_json())
    for argv in (["strokes", tmp_path / "tap.json", "-o", "{d}/s.h5"], ["sample", "{d}/s.h5", "-o", "{d}/p.h5"],
                 ["place", "{d}/p.h5", GOLDEN / "uv.h5", "-o", "{d}/poses.h5"],
                 ["cover", "{d}/poses.h5", "--reach", GOLDEN / "reach.h5", "--coverage", "slab", "--universe",
                  "drawing", "-o", "{d}/plan.h5"], ["simulate", "{d}/plan.h5", "-o", "{d}/run.h5"]):
        proc = ssk(*argv)
        assert proc.returncode == 0, proc.stderr.decode()
    run, poses = A.load(ssk.root / "run.h5"), A.load(ssk.root / "poses.h5")
    tap = poses.position[poses.stroke == 0]
    assert len(tap) == 1
    assert np.min(np.linalg.norm(run.ink - tap[0], axis=1)) < 1e-3      # the tap left ink where it was planned


# ---- text that reaches matplotlib, HTML and the terminal ---------------------------------
def test_a_title_of_invalid_utf8_is_drawn_with_replacement_characters(ssk):
    title = os.fsdecode(b"wall \xff\xfe title")
    proc = ssk("render", GOLDEN / "strokes.h5", "--title", title, "-o", "{d}/t.png")
    assert proc.returncode == 0, proc.stderr.decode()
    assert (ssk.root / "t.png").read_bytes()[:4] == b"\x89PNG"
    proc = ssk("view", GOLDEN / "poses.h5", "--title", title, "-o", "{d}/t.html")
    assert proc.returncode == 0, proc.stderr.decode()
    page = (ssk.root / "t.html").read_text(encoding="utf-8")   # strict: the page is valid UTF-8
    assert "wall \ufffd\ufffd title" in page


def test_a_dollar_in_a_legend_label_is_a_dollar_sign():
    from ssk_cli.render.style import plain, proxy_line

    assert proxy_line("#ff0000", label="layer $\\x^{$").get_label() == "layer \\$\\x^{\\$"
    assert plain("a" * 500).endswith("…") and len(plain("a" * 500)) == 200


def _crafted(tmp_path, name, **changes):
    import copy

    art = copy.deepcopy(A.load(GOLDEN / "strokes.h5")).replace(**changes)
    path = tmp_path / name
    A.save(art, path)
    return path


def test_info_escapes_control_characters_of_names_and_strings(tmp_path, ssk):
    path = _crafted(tmp_path, "e\x1b]0;PWNED\x07\x1b[31m.h5", source="svg\x1b[2J\nfake line")
    proc = ssk("info", path)
    assert proc.returncode == 0, proc.stderr.decode()
    out = proc.stdout.decode()
    assert "\x1b" not in out and "\x07" not in out
    assert "source = svg\\x1b[2J\\x0afake line" in out


def test_a_summary_is_one_line_whatever_the_file_names(tmp_path, ssk):
    src = _crafted(tmp_path, "s\x1b[5m\nname.h5")
    proc = ssk("sample", src, "-o", tmp_path / "out\x1b[1m\nname.h5")
    assert proc.returncode == 0, proc.stderr.decode()
    lines = [ln for ln in proc.stderr.decode().splitlines() if ln.strip()]
    assert len(lines) == 1 and "\x1b" not in lines[0] and "out\\x1b[1m\\x0aname.h5" in lines[0]


def test_shown_escapes_controls_and_undecodable_bytes_only():
    from ssk_cli.cli.common import shown

    assert shown("Ω ±0.5 mm σ1/σ2") == "Ω ±0.5 mm σ1/σ2"
    assert shown("a\x1b[31mb\r\n\x9b\u202e") == "a\\x1b[31mb\\x0d\\x0a\\x9b\\u202e"
    assert shown(os.fsdecode(b"x\xff")) == "x\\xff"


def test_info_prints_undecodable_provenance_on_a_strict_utf8_stdout(tmp_path, monkeypatch):
    import copy

    art = copy.deepcopy(A.load(GOLDEN / "strokes.h5"))
    path = tmp_path / "prov.h5"
    A.save(art, path)
    import h5py

    with h5py.File(path, "r+") as h5:                       # as an older ssk wrote it: no digest
        h5.attrs["provenance"] = '{"command": ["ssk", "strokes", "\\udcff.svg"], "inputs": [{"name": "\\udcff"}]}'
        del h5.attrs[A.DIGEST_ATTR]
    env = dict(os.environ, PYTHONIOENCODING="utf-8:strict")
    proc = subprocess.run([sys.executable, "-m", "ssk_cli", "info", str(path)], capture_output=True, env=env,
                          timeout=120)
    assert proc.returncode == 0, proc.stderr.decode()
    assert "command: ssk strokes \\xff.svg" in proc.stdout.decode("utf-8")


# ---- a wall far larger than the model ----------------------------------------------------
def test_wall_deviation_is_measured_near_the_model(tmp_path):
    import igl
    import trimesh

    from ssk_cli.sim.perturb import perturb_surface, surface_deviation

    model = A.load(GOLDEN / "surface.h5")
    (tmp_path / "km.ply").write_bytes(corpus.kilometre_wall_ply())
    km = trimesh.load(tmp_path / "km.ply", process=False)
    dev = surface_deviation(model, np.asarray(km.vertices, float), np.asarray(km.faces))
    # the wall is the plane y = 0: the model's farthest vertex from it is its largest |y|
    assert dev == pytest.approx(np.abs(model.vertices[:, 1]).max(), abs=1e-6)
    moved = perturb_surface(model, 0.03, seed=4)        # same extent: libigl's Hausdorff distance
    assert surface_deviation(model, moved.vertices, moved.faces) == pytest.approx(
        igl.hausdorff(model.vertices, model.faces, moved.vertices, moved.faces), rel=1e-9)


# ---- a drawing of 30,000 layers in the view ----------------------------------------------
def test_the_view_merges_layers_past_its_cap():
    from ssk_cli import tolerances
    from ssk_cli.view.scene import layer_traces

    n = 30000
    points = np.column_stack([np.arange(2 * n) * 1e-3, np.zeros(2 * n), np.ones(2 * n)])
    ranges = np.column_stack([np.arange(0, 2 * n, 2), np.arange(1, 2 * n, 2)])
    layers = np.arange(n)
    layers[:10] = 5                                      # layer 5: the most runs, keeps its own trace
    colors = [f"#{k % 256:02x}{(k // 256) % 256:02x}00" for k in range(n)]
    traces = layer_traces(points, ranges, layers, colors)
    assert len(traces) == tolerances.VIEW_MAX_LAYERS
    assert traces[-1]["name"].startswith(f"+ {n - 10 - (tolerances.VIEW_MAX_LAYERS - 1) + 1:,} more layers")
    drawn = sum(sum(1 for x in t["x"] if x is not None and x == x) for t in traces)
    assert drawn == 2 * n                                # every point still drawn
    assert any(t["name"].startswith("layer 5 ") and "10 runs" in t["name"] for t in traces)
    few = layer_traces(points[:6], ranges[:3], np.array([0, 1, 0]), colors)
    assert [t["name"] for t in few] == ["layer 0 #000000: 2 runs", "layer 1 #010000: 1 run"]
