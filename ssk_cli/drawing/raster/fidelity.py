"""Tone fidelity of strokes to a picture: what an eye at a distance sees of both.

The strokes are rendered at the pen's width on the drawing's size (PIL ``ImageDraw`` lines of
round joints, cells of an eighth of a pen width — PIL's lines are not anti-aliased, and at a
third of a pen width 45° hatches at coverage ½ rendered 0.59 —, or coarser to stay under
:data:`RENDER_CELLS`), each layer's ink reflecting its colour's linear luminance, inks
multiplying (a subtractive model). Both that reflectance and the picture's linear luminance
(area-averaged to the same cells) are blurred by a Gaussian whose full width at half maximum is
what the eye resolves at the viewing distance D: FWHM = D · tan(acuity), 1 arcminute by
default (0.87 mm at 3 m), from :data:`~ssk_cli.tolerances.RASTER_VIEWING_PEN_WIDTHS` pen widths
away unless told (20 m for a 2 mm pen, 5.8 mm blur: nearer, a pen drawing is seen as lines,
not tones — at 3 m, 0.87 mm, every style's tone error is ~0.26 and a near-blank contour
drawing scores the highest SSIM). Both are then sRGB-encoded (roughly perceptual lightness) and
compared: SSIM (``skimage.metrics.structural_similarity``, 7 x 7 window, data range 1) and
the mean absolute tone difference (0 = same, 1 = black for white).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ... import tolerances
from ...artifacts import Strokes
from .decode import linear_to_srgb

RENDER_CELLS = 24_000_000


@dataclass
class Fidelity:
    """ssim in [−1, 1] (1 = same); tone_error mean |Δ| of encoded tone in [0, 1];
    ink_length, pen_up metres; blur_fwhm metres; viewing_distance metres."""

    ssim: float
    tone_error: float
    ink_length: float
    pen_up: float
    blur_fwhm: float
    viewing_distance: float


def stroke_polylines(strokes: Strokes, per_segment: int = 8) -> list[tuple[int, np.ndarray]]:
    """(layer, polyline (m, 2) metres) of every stroke, each cubic evaluated at
    ``per_segment`` + 1 points (straight ones at their two ends)."""
    seg = np.asarray(strokes.segments, dtype=np.float64)
    if not len(seg):
        return []
    straight = np.all(np.abs(seg[:, 1] - (2 * seg[:, 0] + seg[:, 3]) / 3) < 1e-9, axis=1) & \
        np.all(np.abs(seg[:, 2] - (seg[:, 0] + 2 * seg[:, 3]) / 3) < 1e-9, axis=1)
    t = np.linspace(0.0, 1.0, per_segment + 1)[1:]
    b = np.stack([(1 - t) ** 3, 3 * (1 - t) ** 2 * t, 3 * (1 - t) * t ** 2, t ** 3], axis=1)   # (T, 4)
    curve = np.einsum("tk,skd->std", b, seg)                                                    # (K, T, 2)
    out = []
    bounds = np.flatnonzero(np.diff(strokes.segment_stroke)) + 1
    for first, last in zip(np.r_[0, bounds], np.r_[bounds, len(seg)]):
        pts = [seg[first, 0][None]]
        for k in range(first, last):
            pts.append(seg[k, 3][None] if straight[k] else curve[k])
        out.append((int(strokes.stroke_layer[strokes.segment_stroke[first]]), np.concatenate(pts)))
    return out


def render_reflectance(strokes: Strokes, pen_width: float, cell: float | None = None) -> tuple[np.ndarray, float]:
    """(reflectance (ny, nx) in [0, 1] linear, row 0 at the top; cell metres) of the strokes
    drawn at ``pen_width`` on white."""
    from PIL import Image, ImageDraw

    from .decode import srgb_to_linear

    width, height = strokes.width, strokes.height
    if cell is None:
        cell = pen_width / 8.0
        cell = max(cell, np.sqrt(width * height / RENDER_CELLS))
    nx, ny = max(1, int(np.ceil(width / cell))), max(1, int(np.ceil(height / cell)))
    line_px = max(1, int(round(pen_width / cell)))
    layers = {}
    for layer, poly in stroke_polylines(strokes):
        image = layers.get(layer)
        if image is None:
            image = layers[layer] = Image.new("L", (nx, ny), 0)
        draw = ImageDraw.Draw(image)
        px = np.column_stack([poly[:, 0] / cell, (height - poly[:, 1]) / cell])
        if np.ptp(px, axis=0).max() < 0.5:
            r = line_px / 2.0
            c = px[0]
            draw.ellipse([c[0] - r, c[1] - r, c[0] + r, c[1] + r], fill=255)
        else:
            draw.line([tuple(p) for p in px], fill=255, width=line_px, joint="curve")
            if line_px > 2:
                r = line_px / 2.0
                for c in (px[0], px[-1]):
                    draw.ellipse([c[0] - r, c[1] - r, c[0] + r, c[1] + r], fill=255)
    reflect = np.ones((ny, nx), dtype=np.float32)
    for layer, image in layers.items():
        color = strokes.layer_color[layer]
        rgb = np.array([int(color[i:i + 2], 16) / 255.0 for i in (1, 3, 5)], dtype=np.float32)
        lum = srgb_to_linear(rgb) @ np.array([0.2126, 0.7152, 0.0722], dtype=np.float32)
        cover = np.asarray(image, dtype=np.float32) / 255.0
        reflect *= 1.0 - cover * (1.0 - float(lum))
    return reflect, cell


def tone_fidelity(strokes: Strokes, target: np.ndarray, pen_width: float,
                  viewing_distance: float | None = None,
                  acuity_deg: float = tolerances.RASTER_ACUITY) -> Fidelity:
    """How well ``strokes`` drawn at ``pen_width`` reproduce ``target`` (h, w) linear luminance
    in [0, 1] covering the strokes' width x height; viewing_distance metres (default
    :data:`~ssk_cli.tolerances.RASTER_VIEWING_PEN_WIDTHS` pen widths); see the module docstring."""
    from scipy.ndimage import gaussian_filter
    from skimage.metrics import structural_similarity
    from skimage.transform import downscale_local_mean, resize

    from .paths import ink_length, pen_up_travel

    if viewing_distance is None:
        viewing_distance = tolerances.RASTER_VIEWING_PEN_WIDTHS * pen_width
    reflect, cell = render_reflectance(strokes, pen_width)
    goal = resize(np.asarray(target, dtype=np.float32), reflect.shape, order=1,
                  anti_aliasing=target.shape[0] > reflect.shape[0], preserve_range=True)
    fwhm = viewing_distance * np.tan(np.radians(acuity_deg))
    sigma = fwhm / 2.3548 / cell
    seen = gaussian_filter(reflect, sigma, mode="nearest")
    wanted = gaussian_filter(goal.astype(np.float32), sigma, mode="nearest")
    factor = max(1, int(sigma))
    if factor > 1:
        seen = downscale_local_mean(seen, (factor, factor))
        wanted = downscale_local_mean(wanted, (factor, factor))
    a, b = linear_to_srgb(seen), linear_to_srgb(wanted)
    ssim = structural_similarity(a, b, data_range=1.0, win_size=7) if min(a.shape) >= 7 else float("nan")
    polys = [p for _, p in stroke_polylines(strokes, per_segment=4)]
    return Fidelity(ssim=float(ssim), tone_error=float(np.mean(np.abs(a - b))), ink_length=ink_length(polys),
                    pen_up=pen_up_travel(polys), blur_fwhm=float(fwhm), viewing_distance=float(viewing_distance))
