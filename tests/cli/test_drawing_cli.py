"""``ssk strokes``, ``ssk sample``, ``ssk pattern`` through the real command line."""

from __future__ import annotations

import json
import shlex
import subprocess
import sys

import numpy as np
import pytest

from ssk_cli import artifacts as A
from tests.conftest import ROOT, assert_one_line_error, run_ssk

DRAWING = ROOT / "assets" / "drawings" / "ssk_line_drawing.svg"
RECORDING = ROOT / "assets" / "drawings" / "pen_flower.json"


def has_svg() -> bool:
    try:
        import ssk_cli.drawing.svg  # noqa: F401
    except ImportError:
        return False
    return True


needs_svg = pytest.mark.skipif(not has_svg(), reason="the SVG parser is not in this build yet")


@needs_svg
def test_shell_pipe_strokes_to_sample(tmp_path):
    cmd = (f"{shlex.quote(sys.executable)} -m ssk_cli strokes {shlex.quote(str(DRAWING))} | "
           f"{shlex.quote(sys.executable)} -m ssk_cli sample - -o p.h5 --max-spacing 0.004")
    proc = subprocess.run(["bash", "-o", "pipefail", "-c", cmd], cwd=tmp_path, capture_output=True,
                          timeout=120)
    assert proc.returncode == 0, proc.stderr.decode()
    err = proc.stderr.decode()
    assert "strokes: 40 strokes" in err and "4 layers, 300.0 x 200.0 mm" in err
    pts = A.load(tmp_path / "p.h5", A.Points)
    assert pts.max_spacing == 0.004
    assert len(pts.layer_color) == 4 and pts.width == pytest.approx(0.3)
    assert np.linalg.norm(np.diff(pts.xy, axis=0), axis=1)[np.diff(pts.stroke) == 0].max() <= 0.004
    prov = pts.provenance
    assert prov["inputs"][0]["name"] == "stdin" and len(prov["inputs"][0]["sha256"]) == 64


def test_pen_recording_to_points_and_same_input_same_bytes(tmp_path):
    out = tmp_path / "pen.h5"
    first = run_ssk("strokes", RECORDING, "-o", out, "--height", "0.5", check=True)
    one = out.read_bytes()
    run_ssk("strokes", RECORDING, "-o", out, "--height", "0.5", check=True)
    assert out.read_bytes() == one                           # byte-identical artifact
    summary = first.stderr.decode()
    assert summary.startswith("ssk: strokes: 11 strokes,") and "x 500.0 mm" in summary
    strokes = A.load(out, A.Strokes)
    assert strokes.height == pytest.approx(0.5) and strokes.source == "pen"
    assert strokes.provenance["parameters"]["height"] == 0.5
    proc = run_ssk("sample", out, "-o", tmp_path / "pen_points.h5", "--tolerance", "5e-5", check=True)
    assert "sample: " in proc.stderr.decode()
    pts = A.load(tmp_path / "pen_points.h5", A.Points)
    assert pts.tolerance == 5e-5 and len(pts.stroke_layer) == 11
    assert 0 < pts.pressure.min() and pts.pressure.max() <= 1


@needs_svg
def test_pattern_then_strokes(tmp_path):
    svg = tmp_path / "flake.svg"
    proc = run_ssk("pattern", "snowflake", "-o", svg, "--size", "0.2,0.1", "--order", "3", check=True)
    assert "12 strokes" in proc.stderr.decode()
    assert svg.read_text().startswith("<?xml") and 'width="200mm"' in svg.read_text()
    proc = run_ssk("strokes", svg, "-o", tmp_path / "flake.h5", check=True)
    strokes = A.load(tmp_path / "flake.h5", A.Strokes)
    assert strokes.n_strokes == 12 and len(strokes.segments) == 3 * 4 ** 3
    # to stdout when piped
    proc = run_ssk("pattern", "hilbert", "--order", "2", check=True)
    assert proc.stdout.count(b"<path") == 1


def test_help_gives_units_and_defaults():
    text = invoke("sample", "--help").stdout.decode()
    assert "--tolerance" in text and "metres" in text and "0.1 mm" in text and "5 mm" in text
    text = invoke("pattern", "--help").stdout.decode()
    assert "--size" in text and "metres" in text and "0.384,0.216" in text


# ---- bad input: exit 2, one line, nothing written, an existing output untouched -------------
# (in-process through typer's runner: the same SskGroup error handling, without a new
# interpreter per case)
def invoke(*args, input: bytes | None = None) -> subprocess.CompletedProcess:
    from typer.testing import CliRunner

    from ssk_cli.cli import app

    result = CliRunner().invoke(app, [str(a) for a in args], input=input)
    return subprocess.CompletedProcess(args, result.exit_code, result.stdout_bytes,
                                       result.stderr_bytes)


def _bad(tmp_path, args, fragments, input=None):
    out = tmp_path / "out.h5"
    proc = invoke(*args, "-o", out, input=input)
    assert_one_line_error(proc, *fragments)
    assert not out.exists()
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".out")]   # no temp file left


def test_missing_file(tmp_path):
    _bad(tmp_path, ["strokes", tmp_path / "nope.svg"], ["nope.svg", "no such file"])


@needs_svg
def test_malformed_xml_and_empty_drawing(tmp_path):
    bad = tmp_path / "bad.svg"
    bad.write_text('<svg xmlns="http://www.w3.org/2000/svg"><path d="M0 0 L1 1"></svg>')
    _bad(tmp_path, ["strokes", bad], ["bad.svg", "line 1"])
    empty = tmp_path / "empty.svg"
    empty.write_text('<svg xmlns="http://www.w3.org/2000/svg" width="10mm" height="10mm"></svg>')
    _bad(tmp_path, ["strokes", empty], ["empty.svg"])


def test_empty_file_and_json_with_a_non_number(tmp_path):
    blank = tmp_path / "blank.json"
    blank.write_bytes(b"")
    _bad(tmp_path, ["strokes", blank], ["empty"])
    rec = tmp_path / "rec.json"
    rec.write_text(json.dumps({"units": "mm", "strokes": [[[0, 0, 0.5], [1, "x", 0.5]]]}))
    _bad(tmp_path, ["strokes", rec], ["stroke 0 sample 1", "number"])
    _bad(tmp_path, ["strokes", "-"], ["stroke 0 sample 1"], input=rec.read_bytes())


def test_wrong_kind_and_bad_options_for_sample(tmp_path):
    strokes = tmp_path / "s.h5"
    assert invoke("strokes", RECORDING, "-o", strokes, "-q").returncode == 0
    points = tmp_path / "p.h5"
    assert invoke("sample", strokes, "-o", points, "-q").returncode == 0
    _bad(tmp_path, ["sample", points], ["ssk.points/1", "ssk.strokes/1"])
    _bad(tmp_path, ["sample", strokes, "--tolerance", "0"], ["--tolerance"])
    _bad(tmp_path, ["sample", strokes, "--max-spacing", "-1"], ["--max-spacing"])
    _bad(tmp_path, ["sample", RECORDING], ["HDF5"])
    _bad(tmp_path, ["strokes", RECORDING, "--width", "-2"], ["--width"])
    _bad(tmp_path, ["strokes", RECORDING, "--fills", "paint"], ["--fills"])
    # a failing command leaves an existing output alone
    before = points.read_bytes()
    proc = invoke("sample", points, "-o", points)
    assert_one_line_error(proc, "ssk.strokes/1")
    assert points.read_bytes() == before


def test_bad_pattern_requests(tmp_path):
    out = tmp_path / "p.svg"
    for args, frag in ((["spiral"], "unknown pattern"), (["grid", "--order", "30"], "--order"),
                       (["grid", "--size", "0.3"], "--size")):
        proc = invoke("pattern", *args, "-o", out)
        assert_one_line_error(proc, frag)
        assert not out.exists()


# ---- the dispatch and rescale behind `ssk strokes` (in-process) ---------------------------
def test_load_dispatches_by_suffix_or_content_and_rescales():
    from ssk_cli.drawing.load import drawing_format, load_drawing, rescale_strokes
    from ssk_cli.errors import InputError, UsageError

    data = RECORDING.read_bytes()
    assert drawing_format("a.SVG", b"") == "svg" and drawing_format("a.json", b"") == "json"
    assert drawing_format("stdin", b"\xef\xbb\xbf  {") == "json"
    assert drawing_format("stdin", b'<?xml version="1.0"?><svg/>') == "svg"
    with pytest.raises(InputError, match="cannot tell"):
        drawing_format("stdin", b"ply\nformat ascii 1.0\n")
    pen = load_drawing("stdin", data)
    assert pen.source == "pen"
    # both sides given: the largest drawing that fits inside, aspect kept
    w, h = pen.width, pen.height
    fit = rescale_strokes(pen, width=w, height=h / 2)
    assert fit.height == pytest.approx(h / 2) and fit.width == pytest.approx(w / 2)
    np.testing.assert_allclose(fit.segments, pen.segments / 2)
    wide = load_drawing("f.json", data, width=0.3)
    assert wide.width == pytest.approx(0.3) and wide.height == pytest.approx(0.3 * h / w)
    assert rescale_strokes(pen) is pen
    with pytest.raises(UsageError, match="`height`"):
        rescale_strokes(pen, height=0.0)
    with pytest.raises(InputError, match="f.json"):
        load_drawing("f.json", b'{"units": "inch", "strokes": [[[0, 0, 1]]]}')


# ---- clipping, hatching, hidden lines, layers (issue 11) ----------------------------------
CLIPPED = (b'<svg xmlns="http://www.w3.org/2000/svg" width="100mm" height="100mm" viewBox="0 0 100 100">'
           b'<clipPath id="left"><rect width="50" height="100"/></clipPath>'
           b'<circle cx="50" cy="50" r="30" stroke="#ff0000" fill="none" clip-path="url(#left)"/>'
           b'<rect x="10" y="10" width="30" height="30" fill="#0000ff"/>'
           b'<rect x="80" y="80" width="40" height="40" stroke="#000000" fill="none"/></svg>')


@needs_svg
def test_strokes_reports_what_is_cut_and_hatch_hide_layer_options(tmp_path):
    src = tmp_path / "d.svg"
    src.write_bytes(CLIPPED)
    out = tmp_path / "s.h5"
    err = run_ssk("strokes", src, "-o", out, check=True).stderr.decode()
    # the black square keeps 2 x 20 mm of its 160 mm; the circle keeps half of 188.5 mm
    assert "0.120 m outside the page cut" in err and "0.094 m outside clip paths cut" in err
    err = run_ssk("strokes", src, "-o", out, "--fills", "hatch", "--hatch-spacing", "0.005",
                  "--hatch-angle", "0", "--occlude", "--layer", "#0000ff", check=True).stderr.decode()
    s = A.load(out, A.Strokes)
    assert s.layer_color == ["#0000ff"] and "hatch runs" in err and "hidden" in err
    assert s.provenance["parameters"]["layers"] == ["#0000ff"]
    assert s.provenance["parameters"]["hatch_spacing"] == 0.005
    none = run_ssk("strokes", src, "-o", out, "--clip", "none", check=True).stderr.decode()
    assert "outside the page" not in none and "0.094 m outside clip paths cut" in none   # clip-path stays


@needs_svg
@pytest.mark.parametrize("args,message", [
    (["--fills", "hatch", "--hatch-spacing", "0"], "--hatch-spacing must be a positive"),
    (["--fills", "hatch", "--hatch-spacing", "0.5"], "larger than every filled shape"),
    (["--layer", "#00ff00"], "--layer '#00ff00' names no layer"),
    (["--clip", "viewport"], "--clip must be"),
    (["--fills", "crayon"], "--fills must be one of"),
])
def test_bad_drawing_options_are_one_line_errors(tmp_path, args, message):
    src = tmp_path / "d.svg"
    src.write_bytes(CLIPPED)
    proc = run_ssk("strokes", src, "-o", tmp_path / "s.h5", *args)
    assert_one_line_error(proc, message)


@needs_svg
def test_clip_path_pointing_nowhere_is_a_warning_and_drawn_unclipped(tmp_path):
    # issue 24: as a browser does, the reference is dropped and the rest drawn
    src = tmp_path / "d.svg"
    src.write_bytes(CLIPPED.replace(b'url(#left)', b'url(#gone)'))
    proc = run_ssk("strokes", src, "-o", tmp_path / "s.h5")
    assert proc.returncode == 0, proc.stderr
    stderr = proc.stderr.decode() if isinstance(proc.stderr, bytes) else proc.stderr
    warned = [line for line in stderr.splitlines() if "warning" in line]
    assert len(warned) == 1 and "no element has the id 'gone'" in warned[0]
    assert (tmp_path / "s.h5").exists()
