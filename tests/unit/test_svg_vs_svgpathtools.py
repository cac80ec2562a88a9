"""Our SVG path-data reader against an independent one (svgpathtools), path by path.

svgpathtools evaluates arcs exactly and integrates lengths numerically; our reader turns
everything into cubic Béziers (arcs within a tolerance). On every ``d`` attribute of the
third-party SVGs the two must agree on each subpath's length and end points.
"""

from __future__ import annotations

import re

import numpy as np
import pytest

from ssk_cli.drawing.svg_path import arcs_to_cubics, parse_path_data

svgpathtools = pytest.importorskip("svgpathtools", reason="svgpathtools (a test extra: pip install -e .[test]) is the independent reader")

ARC_TOLERANCE = 1e-7          # user units: arcs as cubics, far below the length tolerance
REL_LENGTH = 1e-4


def cubics_of(subpath) -> np.ndarray:
    """(K, 4, 2) control points of one subpath, arcs converted in place."""
    flat = np.asarray(subpath.flat, float).reshape(-1, 4, 2)
    if not subpath.arcs:
        return flat
    params = np.array([a[1] for a in subpath.arcs], float)
    arc_cubics, counts = arcs_to_cubics(params, np.tile(np.eye(2), (len(params), 1, 1)), ARC_TOLERANCE)
    out, start = [], 0
    offsets = np.cumsum(counts) - counts
    for i, ((position, _), count) in enumerate(zip(subpath.arcs, counts)):
        out.append(flat[start:position])
        out.append(arc_cubics[offsets[i]:offsets[i] + count])
        start = position
    out.append(flat[start:])
    return np.concatenate([o for o in out if len(o)]) if out else flat


def polyline_length(segments: np.ndarray, n: int = 400) -> float:
    """Length of cubics (K, 4, 2) by a fine polyline through the Bernstein form."""
    t = np.linspace(0.0, 1.0, n)[:, None]
    basis = np.stack([(1 - t) ** 3, 3 * t * (1 - t) ** 2, 3 * t * t * (1 - t), t ** 3], axis=1)[..., 0]
    pts = np.einsum("nj,kjd->knd", basis, segments)
    return float(np.linalg.norm(np.diff(pts, axis=1), axis=2).sum())


def path_data(shared_data) -> list[tuple[str, str]]:
    found = []
    for svg in sorted((shared_data / "svg").rglob("*.svg")):
        text = svg.read_text(errors="replace")
        for k, d in enumerate(re.findall(r'\sd="([^"]*)"', text)):
            found.append((f"{svg.name}#{k}", d))
    return found


def reference_subpaths(d: str):
    path = svgpathtools.parse_path(d)
    return [sp for sp in path.continuous_subpaths() if len(sp)]


def test_path_lengths_match_svgpathtools(shared_data):
    cases = path_data(shared_data)
    assert cases, "no path data found in ../shared/data/svg"
    compared = 0
    for name, d in cases:
        ours, problem = parse_path_data(d)
        if problem is not None:
            continue                   # malformed data: our reader stops where the spec says
        try:
            theirs = reference_subpaths(d)
        except Exception:               # svgpathtools refuses some valid compact syntax
            continue
        ours = [sp for sp in ours if sp.n_primitives]
        if len(ours) != len(theirs):
            continue                    # zero-length pieces are dropped differently
        for a, b in zip(ours, theirs):
            segs = cubics_of(a)
            length = polyline_length(segs)
            ref = float(b.length(error=1e-9))
            assert length == pytest.approx(ref, rel=REL_LENGTH, abs=1e-6), name
            assert np.allclose(segs[0, 0], [b.start.real, b.start.imag], atol=1e-6), name
            assert np.allclose(segs[-1, 3], [b.end.real, b.end.imag], atol=1e-6), name
            compared += 1
    assert compared >= 100, f"only {compared} subpaths compared"
