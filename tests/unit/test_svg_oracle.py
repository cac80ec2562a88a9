"""The SVG reader against resvg's reference renderings (RazrFalcon/resvg-test-suite, MIT, in
../shared/data/resvg_suite; skipped when absent): ssk's centrelines rasterised
on the reference's pixel grid (benchmarks/bench_svg_oracle.py) must put no ink where the
reference shows nothing and miss few of its edges, on the cases issue 24 found broken."""

from __future__ import annotations

import pytest

from benchmarks.bench_svg_oracle import SUITE, score

pytestmark = pytest.mark.skipif(not SUITE.exists(), reason="../shared/data/resvg_suite absent")

# (test, largest stray share, largest missed share): each was wrong before issue 24
CASES = [
    ("masking/clipPath/on-the-root-svg-with-size.svg", 0.02, 0.10),          # root clip-path
    ("masking/clipPath/clip-path-with-transform.svg", 0.02, 0.10),           # the clip edge drawn
    ("masking/clipPath/clip-rule-from-parent-node.svg", 0.02, 0.10),
    ("masking/clipPath/switch-is-not-a-valid-child.svg", 0.02, 0.10),
    ("masking/clipPath/with-invalid-child-via-use.svg", 0.02, 0.10),
    ("masking/clipPath/symbol-via-use-is-not-a-valid-child.svg", 0.02, 0.10),
    ("masking/clipPath/self-recursive.svg", 0.02, 0.10),                     # dropped, not refused
    ("masking/clipPath/invalid-FuncIRI.svg", 0.02, 0.10),
    ("structure/use/self-recursive.svg", 0.02, 0.10),
    ("structure/transform-origin/center.svg", 0.02, 0.10),
    ("structure/style-attribute/transform.svg", 0.02, 0.10),
    ("painting/stroke-dasharray/odd-count.svg", 0.05, 0.20),
    # wrong before masks, textPath and <image> were read (stray 34 %, 30 %, 35 %, 28 %)
    ("masking/mask/half-width-region-with-rotation.svg", 0.02, 0.10),
    ("masking/mask/on-a-small-object.svg", 0.02, 0.10),
    ("text/textPath/invalid-link.svg", 0.02, 0.10),
    ("text/textPath/no-link.svg", 0.02, 0.10),
    ("masking/clip/simple-case.svg", 0.02, 0.20),          # an <image> under CSS clip: rect(...)
]


@pytest.mark.parametrize("test,stray,missed", CASES)
def test_resvg_reference(test, stray, missed):
    r = score(SUITE / test)
    assert r["error"] is None, r["error"]
    assert r["stray"] <= stray, f"{test}: {r['stray']:.1%} of the ink where the reference shows nothing"
    assert r["missed"] <= missed, f"{test}: {r['missed']:.1%} of the reference's edges missed"
