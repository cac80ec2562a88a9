"""Fig. 13 and §VIII-D: impedance control against model error, in simulation.

1. A 7x7 grid LSCM-mapped onto a hemisphere and drawn on a hemisphere perturbed by 3.5 %
   (Hausdorff, relative to its radius): deviation of the inked cells' aspect ratio and corner
   angles (paper, physical robot: 3.0 % and 4.4 %).
2. A grid drawn on a flat wall model while the real wall deviates by up to 0, 2 and 5 cm,
   with the impedance controller and the naive position-control baseline.
Usage: python hemisphere.py OUT_DIR
"""

from __future__ import annotations

import sys
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from ssk_cli import artifacts as A  # noqa: E402
from ssk_cli.sim.experiments import hemisphere_grid_experiment, surface_deviation_experiment  # noqa: E402


def _one_line_warning(message, category, filename, lineno, file=None, line=None):
    print(f"warning: {message}", file=sys.stderr)


def main(out: Path) -> int:
    warnings.showwarning = _one_line_warning      # one plain line, not Python's source-line dump
    out.mkdir(parents=True, exist_ok=True)
    result = hemisphere_grid_experiment()
    A.save(result["run"], out / "hemisphere.run.h5")
    print("Fig. 13: 7x7 grid on a hemisphere perturbed by "
          f"{100 * result['hausdorff_relative']:.1f} % (Hausdorff {1000 * result['hausdorff']:.1f} mm)")
    print(f"  cells measured            {result['cells_measured']}")
    print(f"  aspect-ratio deviation    {100 * result['aspect_deviation']:.1f} %   (paper: 3.0 %)")
    print(f"  corner-angle deviation    {100 * result['angle_deviation']:.1f} %   (paper: 4.4 %)")
    print(f"  contact {100 * result['run'].contact_ratio:.1f} %, force {result['run'].force_mean:.2f} ± "
          f"{result['run'].force_std:.2f} N")
    print("\n§VIII-D: flat-wall model, real wall deviating by up to ...")
    print(f"  {'deviation':>9}  {'controller':>10}  {'contact':>8}  {'force mean±std (max) N':>24}  {'ink p95 mm':>10}")
    for amplitude in (0.0, 0.02, 0.05):
        for controller in ("impedance", "position"):
            run = surface_deviation_experiment(amplitude, controller=controller)
            A.save(run, out / f"deviation_{int(round(amplitude * 100))}cm_{controller}.run.h5")
            print(f"  {100 * amplitude:7.0f} cm  {controller:>10}  {100 * run.contact_ratio:7.1f}%  "
                  f"{run.force_mean:8.2f} ± {run.force_std:5.2f} ({run.force_max:6.1f})  {1000 * run.ink_error_p95:10.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(Path(sys.argv[1] if len(sys.argv) > 1 else "out")))
