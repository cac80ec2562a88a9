"""Raster images to strokes (issue 26): tone fidelity against vpype-hatched, pen-up travel
against vpype's ``linesort``, and the time of each style on a 4000 x 3000 photo, as the CLI runs.

Every ssk figure is of ``ssk strokes IMAGE --style S --width W -o s.h5`` run in its own process
(:func:`benchmarks.measure.run_measured`: wall, CPU, peak memory). Fidelity is
:func:`ssk_cli.drawing.raster.fidelity.tone_fidelity` — strokes rendered at the pen width, both
it and the image's luminance blurred by 1 arcminute at 10 000 pen widths (20 m for 2 mm) — the
same function for ssk's strokes and the baseline's.

The baseline is the hatching of vpype-hatched: its plug-in is not on the package index this
machine reaches, but the library it wraps, ``hatched`` (same author, the same ``_build_hatch``
the plug-in calls, default levels 64/128/192 and blur 10 px; one shim: hatched 0.2 builds an
empty MultiLineString from an empty numpy array, which shapely 2 refuses), is; it runs with vpype in a
venv of their own (``$SSK_VPYPE_PYTHON``, default /tmp/vpype-venv/bin/python; made by
``python -m venv /tmp/vpype-venv && /tmp/vpype-venv/bin/pip install vpype hatched``), never in
ssk's. Its image is scaled to half a pen width a pixel, as ssk's working grid, and its pitch
is searched so its ink length equals ssk's hatch's (equal ink). Without that venv the section
says so and gives ssk's rows alone.

    python benchmarks/run.py --only raster
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from benchmarks.measure import run_measured

ROOT = Path(__file__).resolve().parents[1]
PEN = 0.002
STYLES = ("contours", "hatch", "stipple-tsp", "flow")
DISTANCES = (10.0, 40.0)   # beside the default 20 m (10 000 pen widths)
VPYPE_PYTHON = os.environ.get("SSK_VPYPE_PYTHON", "/tmp/vpype-venv/bin/python")

_VPYPE = r"""
import json, sys
import numpy as np
mode = sys.argv[1]
if mode == "hatched":
    import cv2, hatched.hatched as H
    from shapely.geometry import MultiLineString as _MLS
    def _mls(lines=None):  # hatched 0.2 passes an empty numpy array, which shapely 2 refuses
        return _MLS([] if isinstance(lines, np.ndarray) and lines.size == 0 else lines)
    H.MultiLineString = _mls
    path, scale, pitch, mpp, height = sys.argv[2], float(sys.argv[3]), float(sys.argv[4]), float(sys.argv[5]), float(sys.argv[6])
    img = H._load_image(path, blur_radius=10, image_scale=scale, interpolation=cv2.INTER_LINEAR)
    mls, *_ = H._build_hatch(img, hatch_pitch=pitch, levels=(64, 128, 192), hatch_angle=45)
    lines = [np.asarray(ls.coords) for ls in mls.geoms if len(ls.coords) >= 2]
    lines = [np.column_stack([l[:, 0] * mpp, height - l[:, 1] * mpp]) for l in lines]
else:
    lines = [np.asarray(l) for l in json.load(open(sys.argv[2]))]
import vpype as vp, vpype_cli
doc = vp.Document()
doc.add(vp.LineCollection([l[:, 0] + 1j * l[:, 1] for l in lines]), 1)
doc = vpype_cli.execute("linesort", document=doc)
out = [[[float(z.real), float(z.imag)] for z in line] for line in doc.layers[1]]
sys.stdout.write("\n" + json.dumps(out) + "\n")
"""


def _have_vpype() -> bool:
    try:
        return subprocess.run([VPYPE_PYTHON, "-c", "import vpype, vpype_cli, hatched"], capture_output=True,
                              timeout=120).returncode == 0
    except (OSError, subprocess.TimeoutExpired):
        return False


def _vpype(*args: str) -> list[np.ndarray]:
    out = subprocess.run([VPYPE_PYTHON, "-c", _VPYPE, *args], check=True, capture_output=True, text=True,
                         timeout=1800).stdout
    return [np.asarray(line) for line in json.loads(out.strip().splitlines()[-1])]


def _images(tmp: Path) -> dict[str, tuple[Path, float]]:
    """name → (file, drawing width m) of the generated test images."""
    from tests import raster_images as R

    made = {"portrait": (R.portrait(300, 400), 0.45), "scene": (R.scene(480, 320), 0.72),
            "text": (R.text(480, 160), 0.6), "gradient": (R.gradient(400, 100), 0.6)}
    out = {}
    for name, (image, width) in made.items():
        path = tmp / f"{name}.png"
        image.save(path)
        out[name] = (path, width)
    return out


def _ssk_strokes(image: Path, style: str, width: float | None, out: Path, *extra: str):
    ssk = str(Path(sys.executable).with_name("ssk"))
    command = [ssk, "strokes", str(image), "--style", style, "-o", str(out), *extra]
    if width is not None:
        command += ["--width", str(width)]
    return run_measured(command)


def fidelity_rows(tmp: Path, rows: list) -> None:
    from ssk_cli import artifacts as A
    from ssk_cli.drawing.raster.decode import decode, luminance
    from ssk_cli.drawing.raster.fidelity import tone_fidelity
    from ssk_cli.drawing.raster.paths import ink_length, pen_up_travel, to_strokes

    have = _have_vpype()
    if not have:
        rows.append(("vpype-hatched baseline", "n/a", "", f"no vpype+hatched at {VPYPE_PYTHON}: ssk rows only"))
    for name, (path, width) in _images(tmp).items():
        data = path.read_bytes()
        lum = luminance(decode(name, data).rgb)
        h_px, w_px = lum.shape
        height = width * h_px / w_px
        ink_hatch = None
        for style in STYLES:
            out = tmp / f"{name}-{style}.h5"
            wall, cpu, peak = _ssk_strokes(path, style, width, out)
            strokes = A.load(out, A.Strokes)
            fid = tone_fidelity(strokes, lum, PEN)
            if style == "hatch":
                ink_hatch, hatch_strokes, hatch_fid = fid.ink_length, strokes, fid
            rows.append((f"{name} ({width:g} m wide), ssk --style {style}", f"SSIM {fid.ssim:.3f}",
                         f"tone error {fid.tone_error:.3f}",
                         f"ink {fid.ink_length:.1f} m, pen-up {fid.pen_up:.2f} m, {strokes.n_strokes:,} strokes; "
                         f"{wall:.1f} s wall, {cpu:.1f} s CPU, {peak:.0f} MiB"))
        if not have:
            continue
        mpp = width / w_px
        scale = mpp / (PEN / 2)
        pitch, best = 2.0, None
        for _ in range(8):  # ink ∝ 1/pitch: steps toward equal ink, at most 2x at a time
            lines = _vpype("hatched", str(path), str(scale), str(pitch), str(PEN / 2), str(height))
            ink = ink_length(lines)
            if ink > 0 and (best is None or abs(ink - ink_hatch) < abs(best[1] - ink_hatch)):
                best = (pitch, ink, lines)
            if ink > 0 and abs(ink / ink_hatch - 1) < 0.02:
                break
            pitch *= float(np.clip(ink / ink_hatch, 0.5, 2.0)) if ink > 0 else 0.7
        pitch, ink, lines = best
        base = to_strokes([("#000000", lines)], width, height)
        fid = tone_fidelity(base, lum, PEN)
        for distance in DISTANCES:
            ours = {s: tone_fidelity(A.load(tmp / f"{name}-{s}.h5", A.Strokes), lum, PEN, viewing_distance=distance)
                    for s in ("hatch", "stipple-tsp", "flow")}
            theirs = tone_fidelity(base, lum, PEN, viewing_distance=distance)
            rows.append((f"{name}, seen from {distance:g} m (blur {theirs.blur_fwhm * 1e3:.1f} mm): SSIM / tone error",
                         "ssk " + ", ".join(f"{s} {f.ssim:.3f} / {f.tone_error:.3f}" for s, f in ours.items()),
                         f"vpype-hatched {theirs.ssim:.3f} / {theirs.tone_error:.3f}", "equal ink (hatch)"))
        rows.append((f"{name}, vpype-hatched (hatched 0.2 + linesort), pitch {pitch * PEN / 2 * 1e3:.2f} mm",
                     f"SSIM {fid.ssim:.3f}", f"tone error {fid.tone_error:.3f}",
                     f"ink {fid.ink_length:.1f} m (ssk hatch {ink_hatch:.1f} m), pen-up {fid.pen_up:.2f} m; "
                     f"ssk hatch SSIM {'higher' if hatch_fid.ssim > fid.ssim else 'LOWER'} by "
                     f"{hatch_fid.ssim - fid.ssim:+.3f}"))
        # vpype's linesort on ssk's own hatch strokes: pen-up of its order against ssk's
        from ssk_cli.drawing.raster.fidelity import stroke_polylines

        polys = [p for _, p in stroke_polylines(hatch_strokes, per_segment=1)]
        shuffled = [polys[i] for i in np.random.default_rng(0).permutation(len(polys))]
        listing = tmp / f"{name}-lines.json"
        listing.write_text(json.dumps([p.tolist() for p in shuffled]))
        sorted_lines = _vpype("lines", str(listing))
        rows.append((f"{name}, pen-up of ssk hatch's {len(polys):,} strokes: ssk order vs vpype linesort",
                     f"{pen_up_travel(polys):.2f} m", f"linesort {pen_up_travel(sorted_lines):.2f} m",
                     "same strokes (shuffled for linesort); ssk: greedy + 2-opt over stroke ends"))


def timing_rows(tmp: Path, rows: list, repeats: int = 3) -> None:
    """4000 x 3000 photo-like scene through the CLI, per style: median and max wall time, CPU,
    peak memory; and the 20k x 20k refusal."""
    from tests import raster_images as R
    from tests.unit.test_raster_decode import png_header_only

    big = tmp / "big.jpg"
    R.scene(4000, 3000).save(big, quality=90)
    for style in STYLES:
        for width, label in ((None, "own size 1.06 m at 96 dpi"), (3.0, "3 m mural")):
            runs = [_ssk_strokes(big, style, width, tmp / "big.h5") for _ in range(repeats)]
            wall = np.array([r[0] for r in runs])
            from ssk_cli import artifacts as A

            n = A.load(tmp / "big.h5", A.Strokes).n_strokes
            rows.append((f"4000 x 3000 JPEG, --style {style}, {label}",
                         f"median {np.median(wall):.1f} s, max {wall.max():.1f} s", "goal < 30 s",
                         f"CPU {np.median([r[1] for r in runs]):.1f} s, peak {max(r[2] for r in runs):.0f} MiB, "
                         f"{n:,} strokes, {repeats} runs, 2 cores"))
    bomb = tmp / "bomb.png"
    bomb.write_bytes(png_header_only(20000, 20000))
    ssk = str(Path(sys.executable).with_name("ssk"))
    proc = subprocess.run([sys.executable, "-c", "import resource,subprocess,sys,time;t=time.perf_counter();"
                           "subprocess.run(sys.argv[1:]);print(time.perf_counter()-t,"
                           "resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)", ssk, "strokes", str(bomb),
                           "-o", str(tmp / "never.h5")], capture_output=True, text=True)
    seconds, kib = proc.stdout.split()
    rows.append(("20000 x 20000 PNG header (a decompression bomb)", f"refused in {float(seconds):.2f} s",
                 "one line", f"peak {int(kib) / 1024:.0f} MiB; {proc.stderr.strip()[:120]}"))


def bench_raster(table) -> None:
    """The section of benchmarks/run.py."""
    import traceback

    rows = table.section("Raster images to strokes: tone fidelity vs vpype-hatched, pen-up vs linesort, "
                         "time per style (issue 26)")
    with tempfile.TemporaryDirectory(prefix="ssk-bench-raster-") as tmp:
        for part in (fidelity_rows, timing_rows):
            try:
                part(Path(tmp), rows)
            except Exception as exc:  # noqa: BLE001 — reported in the table
                rows.append((part.__name__, "n/a", "", f"failed: {type(exc).__name__}: {exc}"))
                traceback.print_exc()
