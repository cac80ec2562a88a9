"""Scanned walls (issue 10): the noisy-mesh table (the issue's column mesh, 174k vertices, with
0, 0.5, 1 and 2 mm of noise along its normals: Ω, area ratio, a 2.1 × 1.05 m drawing, the
sides of a 1 m grid against their length on the exact wall) and the distortion report of
every mesh in ../shared/data/mesh. The tables are made by benchmarks/noisy_mesh.py and
benchmarks/distortion_report.py (which also run alone).

    python benchmarks/run.py --only noisy_walls
"""

from __future__ import annotations

import traceback


def bench_noisy_walls(table) -> None:
    """Two sections of benchmarks/run.py; a table that cannot run says why in its first row."""
    from benchmarks import distortion_report, noisy_mesh

    rows = table.section("Noisy wall meshes: `ssk unwrap` / `ssk map` with defaults (issue 10)")
    try:
        clean = None
        for sigma, omega, ratio, big, side, seconds, warned in noisy_mesh.table_rows():
            size = [float(x) for x in omega.split(" m")[0].split(" x ")] if omega != "—" else None
            clean = clean or size            # the first row is σ = 0: the exact wall's arc x height
            off = (f"{100 * max(abs(a / b - 1) for a, b in zip(size, clean)):.2f} % off the clean wall's"
                   if size and clean else "—")
            rows.append((f"noise σ {sigma}: Ω, area ratio p05–p95", f"{omega}, {ratio}", "goal: Ω within 3 %",
                         f"{off}; unwrap {seconds}; warnings: {warned}"))
            rows.append((f"noise σ {sigma}: 2.1 x 1.05 m drawing; 1 m grid's worst side error", f"{big}; {side}",
                         "goal ≤ 1 % (0.1 % clean)", "grid sides measured on the exact wall"))
    except Exception as exc:  # noqa: BLE001 — reported in the table
        rows.append(("noisy-mesh table", "n/a", "", f"failed: {type(exc).__name__}: {exc}"))
        traceback.print_exc()
    rows = table.section("Distortion report of the meshes in ../shared/data/mesh (LSCM, issue 10)")
    if not distortion_report.SHARED.is_dir():
        rows.append(("distortion report", "skipped", "", "../shared/data absent"))
        return
    try:
        for name, load, omega, conformal, ratio, flipped, where, verdict in distortion_report.table_rows():
            rows.append((name, f"Ω {omega} m; σ1/σ2 p95 {conformal}; area ratio {ratio}; {flipped} flipped",
                         "—", f"load: {load}; where a square drawing lies: {where}; {verdict}"))
    except Exception as exc:  # noqa: BLE001
        rows.append(("distortion report", "n/a", "", f"failed: {type(exc).__name__}: {exc}"))
        traceback.print_exc()
