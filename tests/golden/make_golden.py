"""Regenerate the golden artifacts (`make golden`; `--pictures`: only redraw their pictures). Look at
the pictures it writes before committing."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parents[1]))

from tests.golden.pipeline import STEPS, argv  # noqa: E402


def main() -> int:
    pictures_only = "--pictures" in sys.argv[1:]     # redraw the pictures of the stored artifacts
    for _name, args, output in STEPS:
        out = HERE / output
        cmd = [sys.executable, "-m", "ssk_cli", *argv(args, out)]
        if not pictures_only:
            print("$ ssk", " ".join(cmd[3:]), flush=True)
            subprocess.run(cmd, check=True)
        if out.suffix == ".h5":
            png = HERE / "pictures" / (out.stem + ".png")
            png.parent.mkdir(exist_ok=True)
            subprocess.run([sys.executable, "-m", "ssk_cli", "render", str(out), "-o", str(png), "-q", "--dpi", "80"],
                           check=True)
    if not pictures_only:
        _legacy()
    return 0


def _legacy() -> None:
    """A points artifact written as the pre-release layout 'ssk.points/0' (before 'pressure' existed)."""
    import h5py
    import numpy as np

    path = HERE / "legacy" / "points_v0.h5"
    path.parent.mkdir(exist_ok=True)
    with h5py.File(path, "w") as h5:
        h5.attrs["ssk_schema"] = "ssk.points/0"
        h5.attrs["ssk_version"] = "0.0.1"
        h5.create_dataset("xy", data=np.array([[0.0, 0.0], [0.01, 0.0]]), track_times=False)
        h5.create_dataset("stroke", data=np.array([0, 0]), track_times=False)


if __name__ == "__main__":
    raise SystemExit(main())
