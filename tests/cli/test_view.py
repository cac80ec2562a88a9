"""`ssk view`: each viewable kind becomes one self-contained HTML page that a real browser
(headless Chromium, WebGL on SwiftShader) runs without errors and paints."""

from __future__ import annotations

import re

import numpy as np
import pytest

from tests.browser import find_chromium, load
from tests.conftest import assert_one_line_error, run_ssk
from tests.golden.pipeline import GOLDEN

KINDS = ("uv", "poses", "plan", "run")


@pytest.fixture(scope="module")
def chromium() -> str:
    return find_chromium()


def _image(path):
    import matplotlib.image as mpimg

    img = mpimg.imread(path)[..., :3]
    return np.round(img * 255).astype(int)


def _near(img, hex_color: str, tol: int = 40) -> int:
    rgb = np.array([int(hex_color[k:k + 2], 16) for k in (1, 3, 5)])
    return int(np.sum(np.abs(img - rgb).max(axis=2) <= tol))


@pytest.fixture(scope="module")
def pages(tmp_path_factory):
    root = tmp_path_factory.mktemp("view")
    out = {}
    for kind in KINDS:
        html = root / f"{kind}.html"
        proc = run_ssk("view", GOLDEN / f"{kind}.h5", "-o", html)
        assert proc.returncode == 0, proc.stderr.decode()
        out[kind] = html
    return out


@pytest.mark.parametrize("kind", KINDS)
def test_page_is_self_contained(pages, kind):
    text = pages[kind].read_text(encoding="utf-8")
    assert text.startswith("<!DOCTYPE html>")
    assert not re.search(r"<script[^>]+src=|<link[^>]+href=|<img[^>]+src=|@import", text, re.I), \
        "the page must load nothing from outside itself"
    assert "plotly.js v" in text and "Plotly.newPlot" in text


# the colour each kind must show somewhere on screen: plan/run draw base 1's footprint in orange;
# uv colours near-conformal faces in viridis' dark purple; poses draw a wall of grey-beige
EXPECTED_COLOUR = {"plan": "#ff7f0e", "run": "#ff7f0e", "uv": "#440154", "poses": "#c9c4ba"}


@pytest.mark.parametrize("kind", KINDS)
def test_page_runs_and_paints_in_a_browser(chromium, pages, kind, tmp_path):
    shot = tmp_path / f"{kind}.png"
    dom, log = load(chromium, pages[kind], shot)
    status = re.search(r'<pre id="ssk-status" data-state="(\w+)">(.*?)</pre>', dom, re.S)
    assert status, f"no status element in the DOM; browser log:\n{log[-3000:]}"
    assert status.group(1) == "ready", f"page state {status.group(1)}: {status.group(2)}"
    assert re.match(r"ready: \d+ traces, [1-9]\d* canvases", status.group(2)), status.group(2)
    console_errors = [ln for ln in log.splitlines() if "CONSOLE" in ln and ("Uncaught" in ln or "Error" in ln)]
    assert not console_errors, "\n".join(console_errors)
    img = _image(shot)
    background = np.all(img >= 250, axis=2)
    assert background.mean() < 0.9, f"the screenshot is {background.mean():.0%} blank"
    assert len(np.unique(img.reshape(-1, 3), axis=0)) > 200, "the screenshot has almost no colours"
    centre = img[img.shape[0] // 4: 3 * img.shape[0] // 4, img.shape[1] // 4: 3 * img.shape[1] // 4]
    assert np.ptp(centre) > 100, "nothing is drawn in the middle of the page"
    assert _near(img, EXPECTED_COLOUR[kind]) > 30, f"no {EXPECTED_COLOUR[kind]} on the {kind} page"


def test_browser_check_catches_a_broken_page(chromium, tmp_path):
    """The same check fails on a page whose script breaks (so a pass above means something)."""
    from ssk_cli.view.document import html_page

    page = tmp_path / "broken.html"
    page.write_text(html_page("broken", [], js="throw new Error('ssk test: broken library');"), encoding="utf-8")
    dom, _ = load(chromium, page, tmp_path / "broken.png", budget_ms=500)
    status = re.search(r'<pre id="ssk-status" data-state="(\w+)">(.*?)</pre>', dom, re.S)
    assert status and status.group(1) == "error"
    assert "broken library" in status.group(2) and "plotly.js did not load" in status.group(2)


def test_view_refuses_other_kinds_and_suffixes(tmp_path):
    proc = run_ssk("view", GOLDEN / "strokes.h5", "-o", tmp_path / "s.html")
    assert_one_line_error(proc, "ssk.strokes/1")
    assert not (tmp_path / "s.html").exists()
    proc = run_ssk("view", GOLDEN / "plan.h5", "-o", tmp_path / "plan.png")
    assert_one_line_error(proc, "html")
