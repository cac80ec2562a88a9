"""``ssk unwrap``, ``ssk place`` and ``ssk map``: surface → Ω, drawing → poses on the surface."""

from __future__ import annotations

import dataclasses
import time
import warnings
from typing import Optional

import numpy as np
import typer

from .. import progress, tolerances
from ..words import plural
from ..errors import SskWarning
from ..drawing.options import DrawingOptions
from ..surface.options import LoadingOptions, PlaceOptions, UnwrapOptions
from .common import (app, finish, max_points_option, options_into, output_option, params, polygon_file,
                     read_artifact, read_input, station_files)


# ---- shared helpers ---------------------------------------------------------------------
def _read_surface(path: str, options: LoadingOptions):
    """A Surface/UV artifact, or a mesh/scan file loaded with ``options``; and its (name, bytes)."""
    from .. import artifacts as A

    name, data = read_input(path)
    if data.startswith(A.HDF5_SIGNATURE):
        given = [f"--{k.replace('_', '-')}" for k in options.given()]
        if given:
            warnings.warn(f"{', '.join(given)} only apply to mesh/scan files; ignored for the artifact {name}",
                          SskWarning)
        return A.read_artifact(path, (A.Surface,), data=data), (name, data)
    from ..surface.load import load_surface_report  # warns about options that do not apply to meshes

    return load_surface_report(name, data, options)[0], (name, data)


def _uv_summary(uv) -> str:
    return (f"uv ({uv.method}): {len(uv.vertices)} vertices, {len(uv.faces)} faces, Ω "
            f"{np.ptp(uv.uv[:, 0]):.3f} x {np.ptp(uv.uv[:, 1]):.3f} m, sigma1/sigma2 median "
            f"{uv.conformal_median:.4f} p95 {uv.conformal_p95:.4f}, area ratio p05-p95 "
            f"{uv.area_ratio_p05:.3f}-{uv.area_ratio_p95:.3f}, {uv.flipped_faces} flipped"
            + (f"; denoised over {uv.smooth_radius * 1000:.0f} mm (noise {uv.noise * 1000:.2g} mm)"
               if uv.smooth_radius > 0 else ""))


def _poses_summary(poses, n_points: int) -> str:
    return (f"poses: {plural(len(poses.position), 'pose')} from {plural(n_points, 'drawing point')}, "
            f"{plural(len(poses.stroke_layer), 'stroke')}, drawing {poses.width:.3f} x {poses.height:.3f} m "
            f"on {poses.surface.method} Ω, where it lies sigma1/sigma2 p95 {poses.drawing_conformal_p95:.4f}, "
            f"area ratio p05-p95 {poses.drawing_area_ratio_p05:.3f}-{poses.drawing_area_ratio_p95:.3f}")


def _place(points, uv, placement: PlaceOptions, max_points: int, *, sized: bool = False):
    """The core's place() with the placement options (``sized``: the drawing was already
    rescaled to --width/--height, so they are not applied again)."""
    from ..surface.place import place

    if sized:
        placement = dataclasses.replace(placement, width=None, height=None)
    return place(points, uv, placement, max_points=max_points)


def _unwrap(surface, flattening: UnwrapOptions):
    """``surface`` flattened (an uv artifact of the same method is kept as it is), cropped."""
    from .. import artifacts as A
    from ..surface.unwrap import crop_uv, unwrap as core_unwrap

    if isinstance(surface, A.UV) and surface.method == flattening.method:
        polygon = flattening.crop_polygon
        return surface if polygon is None else crop_uv(surface, polygon)
    return core_unwrap(surface, flattening)


# ---- commands ---------------------------------------------------------------------------
@app.command()
@options_into(UnwrapOptions, "flattening", prepare=polygon_file)
@options_into(LoadingOptions, "loading", prepare=station_files)
def unwrap(
    surface: str = typer.Argument(..., help="surface or uv artifact (.h5), a mesh/scan file, or '-'"),
    output: Optional[str] = output_option(),
    flattening: UnwrapOptions = None,
    loading: LoadingOptions = None,
):
    """Flatten a surface into the drawing domain Ω (ssk.uv/1): upright, not mirrored, at the
    surface's area, with the per-face distortion measured."""
    from ..surface.unwrap import unwrap as core_unwrap

    started = time.perf_counter()
    surf, source = _read_surface(surface, loading)
    uv = core_unwrap(surf, flattening)
    finish(uv, output, _uv_summary(uv), inputs=[source],
           parameters=params(**flattening.parameters(), **loading.parameters()), started=started)


@app.command()
@options_into(PlaceOptions, "placement")
def place(
    points: str = typer.Argument(..., help="drawing points artifact (ssk.points/1) or '-'"),
    uv: str = typer.Argument(..., help="uv artifact (ssk.uv/1) from 'ssk unwrap'"),
    output: Optional[str] = output_option(),
    placement: PlaceOptions = None,
    max_points: int = max_points_option(),
):
    """Place drawing points in Ω and map them onto the surface as pen poses (ssk.poses/1)."""
    from .. import artifacts as A
    from ..errors import UsageError

    started = time.perf_counter()
    if points == "-" and uv == "-":
        raise UsageError("only one input can come from stdin ('-'): give the other as a file")
    pts, pts_src = read_artifact(points, A.Points)
    omega, uv_src = read_artifact(uv, A.UV)
    poses = _place(pts, omega, placement, max_points)
    finish(poses, output, _poses_summary(poses, len(pts.xy)), inputs=[pts_src, uv_src],
           parameters=placement.parameters(), started=started)


@app.command("map")
@options_into(DrawingOptions, "reading")
@options_into(LoadingOptions, "loading", prepare=station_files)
@options_into(UnwrapOptions, "flattening", prepare=polygon_file)
@options_into(PlaceOptions, "placement")
def map_(
    scan: str = typer.Argument(..., help="wall: mesh/scan file, or a surface/uv artifact (.h5)"),
    drawing: str = typer.Argument(..., help="drawing: SVG, pen recording (.json) or raster image (.png .jpg .tif; see --style), or '-'"),
    output: Optional[str] = output_option(),
    reading: DrawingOptions = None,
    tolerance: float = typer.Option(tolerances.SAMPLE_TOLERANCE, "--tolerance", metavar="M",
                                    help="sampling: largest gap to the curves, metres"),
    max_spacing: float = typer.Option(tolerances.SAMPLE_MAX_SPACING, "--max-spacing", metavar="M",
                                      help="sampling: longest step between points, metres"),
    loading: LoadingOptions = None,
    flattening: UnwrapOptions = None,
    placement: PlaceOptions = None,
    max_points: int = max_points_option(),
):
    """Drawing + wall → poses in one go: strokes → sample → surface → unwrap → place."""
    from ..drawing.load import load_drawing
    from ..drawing.sample import sample_strokes
    from ..errors import UsageError

    started = time.perf_counter()
    if scan == "-" and drawing == "-":
        raise UsageError("only one input can come from stdin ('-'): give the other as a file")
    width, height = placement.width, placement.height
    if placement.fit and (width is not None or height is not None):
        raise UsageError("--fit chooses the size itself: give either --fit or --width/--height")
    drawing_name, drawing_data = read_input(drawing)
    # --width/--height rescale the Béziers before sampling, so --tolerance and --max-spacing hold
    # at the drawn size (place would scale the sampled points instead)
    with progress.task("map", total=4, unit="stages") as stages:
        strokes = load_drawing(drawing_name, drawing_data, reading, width=width, height=height)
        points = sample_strokes(strokes, tolerance=tolerance, max_spacing=max_spacing, max_points=max_points)
        stages.advance(note="drawing sampled")
        surf, scan_src = _read_surface(scan, loading)
        stages.advance(note="wall read")
        omega = _unwrap(surf, flattening)
        stages.advance(note="wall unwrapped")
        poses = _place(points, omega, placement, max_points, sized=True)
        stages.advance(note="drawing placed")
    finish(poses, output, _poses_summary(poses, len(points.xy)) + "; " + _uv_summary(omega),
           inputs=[scan_src, (drawing_name, drawing_data)],
           parameters=params(**reading.parameters(), tolerance=tolerance, max_spacing=max_spacing,
                             **loading.parameters(), **flattening.parameters(), **placement.parameters()),
           started=started)
