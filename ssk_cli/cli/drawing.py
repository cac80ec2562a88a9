"""``ssk strokes``, ``ssk sample``, ``ssk pattern``: the 2-D drawing stages."""

from __future__ import annotations

import time
from typing import Optional

import typer

from .. import tolerances
from ..words import plural
from ..drawing.options import DrawingOptions
from .common import (app, finish, max_points_option, options_into, output_option, parse_floats, quiet, read_artifact,
                     read_input, write_output)

PATTERN_KINDS = "grid, hilbert, arrowhead, snowflake"


def _mm(value: float) -> str:
    return f"{value * 1e3:.1f}"


@app.command()
@options_into(DrawingOptions, "reading")
def strokes(
    drawing: str = typer.Argument(..., metavar="DRAWING", help="an SVG drawing (.svg), a pen recording (.json), a raster "
                                            "image (.png .jpg .tif, see --style), or '-' for stdin (format told "
                                            "by its content)"),
    output: Optional[str] = output_option("output strokes artifact (HDF5, ssk.strokes/1); '-' or "
                                          "omitted = stdout when piped"),
    reading: DrawingOptions = None,
    width: Optional[float] = typer.Option(None, "--width", metavar="M",
                                          help="rescale to this width, metres, keeping the aspect "
                                               "ratio [default: the drawing's own size]"),
    height: Optional[float] = typer.Option(None, "--height", metavar="M",
                                           help="rescale to this height, metres, keeping the aspect "
                                                "ratio; with --width: the largest size that fits "
                                                "inside both [default: the drawing's own size]"),
):
    """Turn a drawing into cubic Bézier strokes in paper space (metres, y up)."""
    from ..drawing.load import read_drawing

    started = time.perf_counter()
    name, data = read_input(drawing)
    art, report = read_drawing(name, data, reading, width=width, height=height)
    summary = (f"strokes: {plural(art.n_strokes, 'stroke')}, {plural(len(art.segments), 'segment')}, "
               f"{plural(len(art.layer_color), 'layer')}, {_mm(art.width)} x {_mm(art.height)} mm")
    if report.summary():
        summary += "; " + report.summary()
    finish(art, output, summary, inputs=[(name, data)],
           parameters={**reading.parameters(), "width": width, "height": height},
           started=started)


@app.command()
def sample(
    strokes_path: str = typer.Argument(..., metavar="STROKES",
                                       help="strokes artifact (.h5, ssk.strokes/1) or '-' for stdin"),
    output: Optional[str] = output_option("output points artifact (HDF5, ssk.points/1); '-' or "
                                          "omitted = stdout when piped"),
    tolerance: float = typer.Option(tolerances.SAMPLE_TOLERANCE, "--tolerance", metavar="M",
                                    help="largest distance between the polyline and the curve, "
                                         "metres [default: 0.0001 = 0.1 mm]", show_default=False),
    max_spacing: float = typer.Option(tolerances.SAMPLE_MAX_SPACING, "--max-spacing", metavar="M",
                                      help="longest step between consecutive points, metres "
                                           "[default: 0.005 = 5 mm]", show_default=False),
    max_points: int = max_points_option(),
):
    """Sample strokes into drawing points (de Casteljau subdivision)."""
    from ..artifacts import Strokes
    from ..drawing.sample import sample_strokes

    started = time.perf_counter()
    art, source = read_artifact(strokes_path, Strokes)
    points = sample_strokes(art, tolerance=tolerance, max_spacing=max_spacing, max_points=max_points)
    summary = (f"sample: {plural(len(points.xy), 'point')}, {plural(len(points.stroke_layer), 'stroke')}, "
               f"{plural(len(points.layer_color), 'layer')}, {_mm(points.width)} x {_mm(points.height)} mm")
    finish(points, output, summary, inputs=[source],
           parameters={"tolerance": tolerance, "max_spacing": max_spacing},
           started=started)


@app.command()
def pattern(
    kind: str = typer.Argument(..., metavar="KIND", help=f"test drawing: {PATTERN_KINDS}"),
    output: Optional[str] = output_option("output SVG file; '-' or omitted = stdout when piped"),
    size: Optional[str] = typer.Option(None, "--size", metavar="W,H",
                                       help="canvas width,height in metres [default: Table III: "
                                            "grid 0.384,0.216; hilbert 0.216,0.216; arrowhead "
                                            "0.432,0.216; snowflake 0.384,0.192]"),
    order: Optional[int] = typer.Option(None, "--order", metavar="N",
                                        help="recursion depth [default: grid 5, hilbert 5, "
                                             "arrowhead 7, snowflake 5]"),
):
    """Write one of the paper's Table III test drawings (fractal curves) as SVG."""
    from ..drawing.patterns import pattern_polylines, polylines_to_svg

    size_m = parse_floats(size, 2, "--size")
    polylines, (width, height) = pattern_polylines(kind, size=size_m, order=order)
    text = polylines_to_svg(polylines, width, height)
    where = write_output(text.encode(), output, binary=False)
    if not quiet():
        n_points = sum(len(p) for p in polylines)
        typer.echo(f"ssk: pattern {kind}: {plural(len(polylines), 'stroke')}, {plural(n_points, 'vertex', 'vertices')}, "
                   f"{_mm(width)} x {_mm(height)} mm -> {where}", err=True)
