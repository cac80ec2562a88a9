"""``ssk strokes``, ``ssk sample``, ``ssk pattern``: the 2-D drawing stages."""

from __future__ import annotations

import time
from typing import List, Optional

import typer

from .. import tolerances
from ..words import plural
from .common import (OptionGroup, app, finish, max_points_option, output_option, parse_floats, quiet, read_artifact,
                     read_input, write_output)

PATTERN_KINDS = "grid, hilbert, arrowhead, snowflake"


def _mm(value: float) -> str:
    return f"{value * 1e3:.1f}"


#: the options of reading a drawing (``ssk strokes``, passed on by ``ssk map``)
DRAWING = OptionGroup(
    fills=(str, typer.Option("outline", "--fills", metavar="outline|skip|hatch",
                             help="filled SVG shapes: the outline of fill-only shapes, nothing, or "
                                  "hatch lines inside every fill, in the fill's colour [default: outline]",
                             show_default=False)),
    clip=(str, typer.Option("page", "--clip", metavar="page|none",
                            help="page: cut what lies outside the page (the viewport as the viewBox "
                                 "maps it) and outside nested viewports; clip-path is always honoured "
                                 "[default: page]", show_default=False)),
    occlude=(bool, typer.Option(False, "--occlude",
                                help="hidden lines: a filled shape hides what was painted beneath it "
                                     "(white fills too, drawn or not)")),
    hatch_spacing=(float, typer.Option(0.003, "--hatch-spacing", metavar="M",
                                       help="--fills hatch: distance between hatch lines, metres, on the "
                                            "drawing as sized by --width/--height [default: 0.003]",
                                       show_default=False)),
    hatch_angle=(float, typer.Option(45.0, "--hatch-angle", metavar="DEG",
                                     help="--fills hatch: line direction, degrees counter-clockwise from "
                                          "paper +x [default: 45]", show_default=False)),
    crosshatch=(bool, typer.Option(False, "--crosshatch", help="--fills hatch: a second set of lines at "
                                                               "right angles")),
    layer=(Optional[List[str]], typer.Option(None, "--layer", metavar="SPEC",
                                             help="keep only this layer: its colour #rrggbb, 0-based index or "
                                                  "Inkscape layer label; repeat for several [default: all]",
                                             show_default=False)),
    style=(str, typer.Option("hatch", "--style", metavar="contours|hatch|stipple-tsp|flow",
                             help="raster images (.png .jpg .jpeg .tif .tiff): tone outlines, crossed hatches "
                                  "whose ink matches the darkness, weighted-Voronoi dots joined by one tour, or "
                                  "streamlines along the edges [default: hatch]", show_default=False)),
    pen_width=(float, typer.Option(tolerances.RASTER_PEN_WIDTH, "--pen-width", metavar="M",
                                   help="raster images: the line the pen draws on the wall, metres; sets the "
                                        "density on the drawing as sized by --width/--height [default: 0.002 = "
                                        "a 2 mm paint marker]", show_default=False)),
    colors=(Optional[int], typer.Option(None, "--colors", metavar="N",
                                        help="raster images: quantise to N pens (k-means in CIELAB, seeded), one "
                                             "layer per pen in its colour [default: one black pen]",
                                        show_default=False)),
    max_pixels=(int, typer.Option(tolerances.RASTER_MAX_PIXELS, "--max-pixels", metavar="N",
                                  help="raster images: refuse images of more pixels than this, before decoding "
                                       "[default: 40000000]", show_default=False)),
    text=(str, typer.Option("hershey", "--text", metavar="hershey|skip",
                            help="SVG <text>: drawn in a single-stroke Hershey font (see --font), or "
                                 "skipped with a warning [default: hershey]", show_default=False)),
    font=(str, typer.Option("futural", "--font", metavar="NAME",
                            help="--text hershey: the Hershey font (futural, futuram, timesr, timesi, "
                                 "scripts, scriptc, gothiceng, rowmans, ...) [default: futural]",
                            show_default=False)),
    language=(str, typer.Option("en", "--language", metavar="NAME",
                                help="SVG systemLanguage: the language tag <switch> and conditional "
                                     "elements are matched against (en matches en-GB) [default: en]",
                                show_default=False)),
)


def drawing_parameters(options: dict) -> dict:
    """The :data:`DRAWING` options' values as keyword arguments of ``read_drawing`` (and provenance)."""
    layer = options["layer"]
    return {**{k: v for k, v in options.items() if k != "layer"}, "layers": list(layer) if layer else None}


@app.command()
@DRAWING.into("reading")
def strokes(
    drawing: str = typer.Argument(..., metavar="DRAWING", help="an SVG drawing (.svg), a pen recording (.json), a raster "
                                            "image (.png .jpg .tif, see --style), or '-' for stdin (format told "
                                            "by its content)"),
    output: Optional[str] = output_option("output strokes artifact (HDF5, ssk.strokes/1); '-' or "
                                          "omitted = stdout when piped"),
    reading: dict = None,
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
    options = drawing_parameters(reading)
    art, report = read_drawing(name, data, width=width, height=height, **options)
    summary = (f"strokes: {plural(art.n_strokes, 'stroke')}, {plural(len(art.segments), 'segment')}, "
               f"{plural(len(art.layer_color), 'layer')}, {_mm(art.width)} x {_mm(art.height)} mm")
    if report.summary():
        summary += "; " + report.summary()
    finish(art, output, summary, inputs=[(name, data)],
           parameters={**options, "width": width, "height": height},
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
