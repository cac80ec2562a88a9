"""The hostile-input corpus (issue 15, items 3, 4, 6, 7, 8): each crafted, truncated or
oversized input gets exit 2 and its own one-line error, never an internal error; the worst
ones also stay far below 2 GB of memory in a real process."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from ssk_cli import artifacts as A

from . import corpus as K
from tests.conftest import without_progress

from .conftest import GOLDEN, PEAK_RSS_CODE, one_line

SVG_HEAD = '<svg xmlns="http://www.w3.org/2000/svg" width="100mm" height="100mm" viewBox="0 0 100 100">'


def _svg(body: str) -> bytes:
    return (SVG_HEAD + body + "</svg>").encode()


def _binary_ply_cut() -> bytes:
    data = (GOLDEN / "wall.ply").read_bytes()
    return data[: len(data) - 5000]


FILES = {
    "huge_width.svg": K.huge_width_svg,
    "fanout.svg": K.use_fanout_svg,
    "circle_1e308.svg": lambda: _svg("<circle cx='50' cy='50' r='1e308' stroke='#000' fill='none'/>"),
    "arc_far_way.svg": lambda: _svg("<path d='M 10 10 A 1e308 1e308 0 1 1 90 90' stroke='#000' fill='none'/>"),
    "coords_1e304.svg": lambda: _svg("<path d='M 1e304 10 L 90 90' stroke='#000' fill='none'/>"),
    "nan_path.svg": lambda: _svg("<path d='M 10 10 L NaN 90 L 50 50' stroke='#000' fill='none'/>"),
    "wide.svg": lambda: SVG_HEAD.replace('width="100mm"', 'width="wide"').encode() + b"<path d='M 1 1 L 9 9' "
                                                                                      b"stroke='#000'/></svg>",
    "deep.json": lambda: ('{"units": "mm", "strokes": ' + "[" * 100_000 + "]" * 100_000 + "}").encode(),
    "back_in_time.json": lambda: json.dumps({"units": "mm", "strokes": [
        [[0, 0, 0.5, 0.0], [1, 1, 0.5, 0.2], [2, 2, 0.5, 0.1]]]}).encode(),
    "truncated.ply": K.truncated_ply,
    "vertices_cut.ply": lambda: K.truncated_ply(0).replace(b"element face 1482", b"element face 0")
                                                .rsplit(b"\n", 601)[0] + b"\n",
    "big_header.ply": K.big_header_ply,
    "binary_cut.ply": _binary_ply_cut,
    "zero_based.obj": K.obj_zero_based,
    "far_index.obj": lambda: b"v 0 0 0\nv 1 0 0\nv 1 0 1\nf 1 2 9\n",
    "short.off": lambda: b"OFF\n4 2 0\n0 0 0\n1 0 0\n1 0 1\n0 0 1\n3 0 1 2\n",
    "far.ply": lambda: (b"ply\nformat ascii 1.0\nelement vertex 4\nproperty double x\nproperty double y\n"
                        b"property double z\nelement face 2\nproperty list uchar int vertex_indices\nend_header\n"
                        b"0 0 0\n1e304 0 0\n1e304 0 1e304\n0 0 1e304\n3 0 1 2\n3 0 2 3\n"),
    "ok.svg": lambda: _svg("<path d='M 10 10 L 90 90' stroke='#000' fill='none'/>"),
    "far.xyz": lambda: b"0 0 0\n1e304 0 0\n0 0 1e304\n1e304 0 1e304\n5e303 0 5e303\n",
}

CASES = [
    # item 3: sizes
    ("map", ["{g}/wall.ply", "{d}/huge_width.svg"], ["coordinates beyond"]),
    ("strokes", ["{d}/fanout.svg"], ["more than 200,000 elements"]),
    ("sample", ["{g}/strokes.h5", "--max-spacing", "1e-7"], ["--max-points", "--max-spacing"]),
    ("sample", ["{g}/strokes.h5", "--max-points", "100"], ["more than 100 points"]),
    ("place", ["{g}/points.h5", "{g}/uv.h5", "--chord-tol", "1e-20", "--max-points", "5000"],
     ["--chord-tol", "--max-points"]),
    ("canvas", ["plane", "--points", "1000000000"], ["--points"]),
    ("canvas", ["plane", "--grid", "100000x100000"], ["--grid", "coarser"]),
    ("cover", ["{g}/poses.h5", "--reach", "{g}/reach.h5", "--candidates", "100000000"], ["--candidates"]),
    # item 4: meshes that do not match their headers
    ("surface", ["{d}/truncated.ply"], ["declares 2,282 rows", "holds 1,100", "truncated"]),
    ("surface", ["{d}/vertices_cut.ply"], ["declares 800 rows", "holds 200"]),
    ("surface", ["{d}/big_header.ply"], ["1,099,511,627,776 vertex"]),
    ("surface", ["{d}/binary_cut.ply"], ["unexpected length"]),           # trimesh checks binary bodies
    ("surface", ["{d}/zero_based.obj"], ["vertex 0", "counts vertices from 1"]),
    ("surface", ["{d}/far_index.obj"], ["vertex 9", "has 3"]),
    ("surface", ["{d}/short.off"], ["declares 4 vertices and 2 faces"]),
    # item 7: each its own message
    ("strokes", ["{d}/circle_1e308.svg"], ["too large to draw in double precision"]),
    ("strokes", ["{d}/arc_far_way.svg"], ["long way round"]),
    ("strokes", ["{d}/coords_1e304.svg", "--clip", "none"], ["coordinates beyond"]),
    ("surface", ["{d}/far.ply"], ["up to 1e+304", "not a wall"]),
    ("surface", ["{d}/far.xyz"], ["up to 1e+304", "not a wall"]),
    ("map", ["{d}/far.ply", "{d}/ok.svg"], ["up to 1e+304"]),
    ("strokes", ["{d}/deep.json"], ["nests json"]),
    ("place", ["{g}/points.h5", "{g}/uv.h5", "--center", "1e300,0"], ["--center"]),
    ("place", ["{g}/points.h5", "{g}/uv.h5", "--width", "1e300"], ["placed drawing reaches", "--width"]),
    ("reach", ["--z-range", "0.5,1e300", "--resolution", "0.2"], ["--z-range spans"]),
    ("cover", ["{g}/poses.h5", "--reach", "{g}/reach.h5", "--seed", str(2 ** 70)], ["--seed"]),
    # item 8
    ("strokes", ["{d}/nan_path.svg"], ["no drawable shape", "cannot read 'N'"]),
    ("strokes", ["{d}/back_in_time.json"], ["stroke 0 sample 2", "must not decrease"]),
    ("map", ["{g}/wall.ply", "{d}/nan_path.svg", "--fit", "--width", "0.1"], ["--fit", "--width"]),
    ("place", ["{g}/points.h5", "{g}/uv.h5", "--margin", "0.01"], ["--margin only applies with --fit"]),
]


@pytest.fixture
def inputs(ssk):
    for name, make in FILES.items():
        (ssk.root / name).write_bytes(make())
    return ssk


def _argv(args, root):
    return [a.replace("{d}", str(root)).replace("{g}", str(GOLDEN)) for a in args]


@pytest.mark.parametrize("command, args, words", CASES, ids=[f"{c[0]}-{i}" for i, c in enumerate(CASES)])
def test_hostile_input_gets_its_own_one_line_error(inputs, command, args, words):
    out = inputs.root / "out.bin"
    proc = inputs(command, *_argv(args, inputs.root), "-o", out)
    line = one_line(proc, *words)
    assert "internal error" not in line
    assert not out.exists()


def test_meshes_that_match_their_headers_still_load(ssk):
    """The checks refuse only what is wrong: the same files whole, and a Latin-1 comment (item 6)."""
    whole = ssk.root / "whole.ply"
    whole.write_bytes(K.truncated_ply(10 ** 9))
    assert ssk("surface", whole, "-o", ssk.root / "a.h5").returncode == 0
    assert len(A.load(ssk.root / "a.h5").faces) == 1482
    for name, text in (("latin.obj", b"# caf\xe9\nv 0 0 0.5\nv 1 0 0.5\nv 1 0 1.5\nv 0 0 1.5\nf 1 2 3\nf 1 3 4\n"),
                       ("latin.off", b"OFF\n# caf\xe9\n4 2 0\n0 0 0.5\n1 0 0.5\n1 0 1.5\n0 0 1.5\n3 0 1 2\n3 0 2 3\n")):
        (ssk.root / name).write_bytes(text)
        proc = ssk("surface", ssk.root / name, "-o", ssk.root / f"{name}.h5")
        assert proc.returncode == 0, proc.stderr.decode()
        surface = A.load(ssk.root / f"{name}.h5")
        assert surface.area == pytest.approx(1.0)


def test_css_matching_is_linear(ssk):
    """5,500 class rules on 5,500 paths: each path gets its own rule's colour (a quadratic matcher
    took 81 s on this; the indexed one is checked against the rule each class names)."""
    (ssk.root / "css.svg").write_bytes(K.css_rules_svg())
    proc = ssk("strokes", ssk.root / "css.svg", "-o", ssk.root / "css.h5")
    assert proc.returncode == 0, proc.stderr.decode()
    art = A.load(ssk.root / "css.h5")
    colours = [art.layer_color[k] for k in art.stroke_layer]
    assert colours == [f"#{k % 256:02x}0000" for k in range(5500)]


def test_tiny_arc_radius_is_scaled_up_like_any_too_small_radius(ssk):
    for name, r in (("tiny.svg", "1e-300"), ("small.svg", "1e-5")):
        (ssk.root / name).write_bytes(_svg(f"<path d='M 10 10 A {r} {r} 0 0 1 90 90' stroke='#000' fill='none'/>"))
        # the half circle bulges past the 100-unit page: unclipped, to see all of it
        assert ssk("strokes", ssk.root / name, "--clip", "none", "-o", ssk.root / f"{name}.h5").returncode == 0
    tiny, small = A.load(ssk.root / "tiny.svg.h5"), A.load(ssk.root / "small.svg.h5")
    np.testing.assert_allclose(tiny.segments, small.segments, atol=1e-12)   # both: the half circle on the chord
    ends = np.concatenate([tiny.segments[:, 0], tiny.segments[:, 3]])
    radius = np.linalg.norm(ends - [0.05, 0.05], axis=1)                    # centre (50, 50) user units
    np.testing.assert_allclose(radius, 40 * np.sqrt(2) * 1e-3, rtol=1e-9)


@pytest.mark.parametrize("name, argv, word", K.WORST, ids=[w[0] for w in K.WORST])
def test_worst_inputs_stay_far_below_2_gb(name, argv, word, tmp_path):
    """A real process per command, its peak resident memory read from /proc (VmHWM); a 4 GB
    address-space limit keeps a regression from taking the machine."""
    K.write_inputs(tmp_path)
    args = _argv(argv, tmp_path)
    code = (PEAK_RSS_CODE + "import resource, runpy, sys\n"
            "resource.setrlimit(resource.RLIMIT_AS, (4 << 30, 4 << 30))\n"
            f"sys.argv = ['ssk'] + {args!r}\n"
            "try:\n    runpy.run_module('ssk_cli', run_name='__main__')\n"
            "except SystemExit as e:\n    status = e.code\n"
            "print('peak_kb', _peak_kb(), 'status', status, file=sys.stderr)\n")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    lines = without_progress(proc.stderr.strip().splitlines())   # a slow stage shows progress first
    peak_kb, status = int(lines[-1].split()[1]), int(lines[-1].split()[3])
    if word is not None:
        assert status == 2 and lines[0].startswith("ssk: error: ") and word in lines[0], proc.stderr
        assert "out of memory" not in lines[0]
    else:
        assert status == 0, proc.stderr
    assert peak_kb < 1_000_000, f"{name}: peak {peak_kb / 1024:.0f} MB"


def test_render_title_with_dollar_signs_is_plain_text(ssk):
    out = ssk.root / "t.png"
    proc = ssk("render", GOLDEN / "strokes.h5", "--title", "x $a^$ costs $5", "-o", out)
    assert proc.returncode == 0, proc.stderr.decode()
    assert out.read_bytes().startswith(b"\x89PNG")


def test_a_root_width_that_is_no_length_is_dropped_with_a_warning_as_a_browser_does(inputs):
    """An unreadable root ``width`` is ignored (the viewBox sizes the page) with one warning naming
    it, and the drawing is drawn (it was refused whole before #24)."""
    out = inputs.root / "wide.h5"
    proc = inputs("strokes", *_argv(["{d}/wide.svg"], inputs.root), "-o", out)
    assert proc.returncode == 0, proc.stderr.decode()
    err = proc.stderr.decode()
    assert "'wide' is not a length" in err and "ssk: warning:" in err
    assert out.exists()
