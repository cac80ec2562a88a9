"""``ssk surface`` (a mesh or scan to an ``ssk.surface/1``) and ``ssk canvas`` (test walls)."""

from __future__ import annotations

import time
from typing import Optional

import typer

from .. import tolerances

from ..surface.options import SurfaceOptions
from .common import (SEED, app, echo_err, finish, options_into, output_option, quiet, read_input, smoothing_summary,
                     station_files, write_output)
from ..errors import UsageError


@app.command("surface")
@options_into(SurfaceOptions, "loading", prepare=station_files)
def surface_command(
    scan: str = typer.Argument(..., help="mesh (.ply .obj .stl .off .glb) or point cloud (.ply without faces, "
                                         ".xyz, .npy, .e57, .las, .laz, .pcd), or '-' for stdin (then give "
                                         "--format)"),
    output: Optional[str] = output_option("output ssk.surface/1 artifact (HDF5); '-' or omitted = stdout when piped"),
    loading: SurfaceOptions = None,
    fmt: Optional[str] = typer.Option(None, "--format", metavar="EXT",
                                      help="input format when reading stdin: ply obj stl off glb xyz npy e57 las "
                                           "laz pcd (default: from the file's suffix)"),
):
    """Turn a wall mesh or a point-cloud scan into an oriented disk-topology surface (ssk.surface/1)."""
    from ..surface.load import load_surface_report

    started = time.perf_counter()
    name, data = read_input(scan)
    parse_name = f"{name}.{fmt.lstrip('.')}" if fmt else name
    surface, report = load_surface_report(parse_name, data, loading)
    summary = f"surface V={len(surface.vertices)} F={len(surface.faces)} area={surface.area:.4g} m^2"
    if report["input"] == "cloud":
        cr = report["cloud"]
        thinned = f"thinned to {cr.thinned_voxel * 1000:.3g} mm cubes, " if cr.thinned_voxel else ""
        ghosts = f"{cr.n_seen_through} seen through by another station, " if cr.n_seen_through else ""
        summary += (f" from {cr.n_input} points ({thinned}{ghosts}{cr.n_outliers} outliers, {cr.n_cropped} cropped, "
                    f"chart {cr.chart}, spacing {cr.spacing * 1000:.3g} mm, {cr.peeled_faces} boundary "
                    f"triangles peeled")
        if getattr(cr, "smooth_radius", None):
            summary += (f", noise {cr.noise * 1000:.2g} mm smoothed over {cr.smooth_radius * 1000:.0f} mm"
                        f" ({cr.smooth_neighbors} neighbours)")
        summary += ")"
        summary += "; " + report["side"].summary()
    else:
        dropped = report["input_faces"] - len(surface.faces)
        summary += f" from a mesh of {report['input_faces']} faces"
        if dropped > 0:
            summary += f" ({dropped} dropped)"
        summary += smoothing_summary(report["smoothing"])
        summary += "; " + report["side"].summary()
    if report["site_origin"].any():
        summary += (f"; site coordinates less {','.join(f'{c:.0f}' for c in report['site_origin'])} "
                    f"(the artifact's site_origin)")
    finish(surface, output, summary, inputs=[(name, data)],
           parameters=loading.parameters(),
           started=started)


def parse_grid(text: str | None):
    if text is None:
        return None
    parts = text.lower().replace(",", "x").split("x")
    try:
        columns, rows = (int(p) for p in parts)
    except ValueError:
        raise UsageError(f"--grid expects COLUMNSxROWS (e.g. 49x2), got '{text}'") from None
    if columns * rows > tolerances.MAX_CANVAS_POINTS:
        raise UsageError(f"--grid {columns}x{rows} makes more than {tolerances.MAX_CANVAS_POINTS:,} vertices; "
                         f"give a coarser --grid")
    return columns, rows


@app.command("canvas")
def canvas_command(
    kind: str = typer.Argument(..., help="plane, column, wave, curved or hemisphere (the paper's test walls)"),
    output: Optional[str] = output_option("output PLY (binary); '-' or omitted = stdout when piped"),
    width: Optional[float] = typer.Option(None, "--width", metavar="M",
                                          help="bounding-box width along x, metres (default: plane 2.6, column "
                                               "2.6, wave 2.9, curved 2.6, hemisphere 0.6)"),
    height: Optional[float] = typer.Option(None, "--height", metavar="M",
                                           help="height along z from the floor, metres (default: plane 2.0, "
                                                "column 2.0, wave 1.7, curved 1.8, hemisphere 0.6)"),
    depth: Optional[float] = typer.Option(None, "--depth", metavar="M",
                                          help="depth along y (arc sagitta, wave peak-to-peak, dome radius), "
                                               "metres (default: plane 0, column 0.3, wave 0.2, curved 0.15, "
                                               "hemisphere 0.3)"),
    grid: Optional[str] = typer.Option(None, "--grid", metavar="COLSxROWS",
                                       help="tessellation: vertices across x and up z (hemisphere: RIMxRINGS); "
                                            "49x2, 97x2, 376x2 give Table IV's counts (default: about 2 cm spacing)"),
    bumps: float = typer.Option(0.0, "--bumps", metavar="M", min=0.0,
                                help="peak height of smooth random bumps along the normal, metres (default: 0)"),
    points: Optional[int] = typer.Option(None, "--points", metavar="N", min=3, max=tolerances.MAX_CANVAS_POINTS,
                                         help="write a simulated RGB-D scan of about N points instead of a mesh "
                                              f"(default: a mesh; at most {tolerances.MAX_CANVAS_POINTS})"),
    noise: float = typer.Option(0.0, "--noise", metavar="M", min=0.0,
                                help="scan noise: standard deviation along the normal, metres (default: 0)"),
    seed: int = SEED,
):
    """Write one of the paper's test walls (Table IV, Figs. 10-13) as a PLY mesh or simulated scan,
    standing on the floor and facing a robot at -y."""
    import numpy as np

    from ..surface.canvas import KINDS, make_canvas, scan_viewpoint, to_ply_bytes
    from ..surface.mesh import face_areas

    if kind not in KINDS:
        raise UsageError(f"unknown canvas '{kind}'; choose one of {', '.join(KINDS)}")
    started = time.perf_counter()
    result = make_canvas(kind, width=width, height=height, depth=depth, grid=parse_grid(grid), bumps=bumps,
                         points=points, noise=noise, seed=seed)
    if points is None:
        vertices, faces = result
        data = to_ply_bytes(vertices, faces, comments=(f"ssk canvas {kind} seed {seed} bumps {bumps:g}",))
        summary = f"canvas {kind}: mesh V={len(vertices)} F={len(faces)} area={face_areas(vertices, faces).sum():.4g} m^2"
    else:
        vp = scan_viewpoint(kind, width, depth, height)
        data = to_ply_bytes(result, comments=(f"ssk canvas {kind} seed {seed} bumps {bumps:g} noise {noise:g}",
                                              "ssk_viewpoint " + " ".join(repr(float(c)) for c in vp)))
        summary = (f"canvas {kind}: scan of {len(result)} points, noise {noise:g} m, camera at "
                   f"{','.join(f'{c:g}' for c in vp)}")
    extent = np.ptp(result[0] if points is None else result, axis=0)
    summary += f", size {extent[0]:.3g} x {extent[1]:.3g} x {extent[2]:.3g} m"
    where = write_output(data, output)
    if not quiet():
        echo_err(f"ssk: {summary} -> {where} in {time.perf_counter() - started:.2f} s")
