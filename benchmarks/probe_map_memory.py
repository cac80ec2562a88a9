"""Probe (issue 23, round 7): where `ssk map`'s resident memory and CPU go on the facade mesh,
step by step. Runs the CLI in this process with a progress reporter that records, at every
progress event (stage start/end, ``progress.note``), the CPU seconds so far (all threads), the
resident memory now and the peak since the previous event (the kernel's high-water mark).
Not a bench section: the numbers of benchmarks/RESULTS.md's "where the memory goes" table.

    python benchmarks/probe_map_memory.py VERTICES
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path[:0] = [str(Path(__file__).parent), str(Path(__file__).parents[1])]


def _status_mib(key: str) -> float:
    with open("/proc/self/status") as fh:
        for line in fh:
            if line.startswith(key + ":"):
                return int(line.split()[1]) / 1024
    return 0.0


class Recorder:
    """A progress reporter printing one line per event: CPU s, RSS MiB, and the peak since the
    previous event (the kernel's high-water mark VmHWM, reset at each event through
    /proc/self/clear_refs: exact even while a C library holds the GIL)."""

    def __init__(self):
        self.overall = 0.0
        self.last = ""
        self.cpu0 = time.process_time()

    def _event(self, tasks):
        from ssk_cli import progress

        peak = _status_mib("VmHWM")
        self.overall = max(self.overall, peak)
        what = progress.describe(tasks, time.monotonic()) if tasks else ""
        print(f"{time.process_time() - self.cpu0:7.1f} CPU s  {_status_mib('VmRSS'):7.0f} MiB now  peak since last "
              f"{peak:7.0f} MiB | before: {self.last}", file=sys.__stdout__, flush=True)
        self.last = what[:110]
        with open("/proc/self/clear_refs", "w") as fh:
            fh.write("5")

    started = updated = finished = _event


def main(n: int) -> None:
    from bench_cloud_big import facade_drawing, facade_mesh_ply

    import ssk_cli.cli.common as common
    from ssk_cli.cli import app

    recorder = Recorder()
    common.progress_reporter = lambda: recorder
    with tempfile.TemporaryDirectory(prefix="ssk-probe-map-") as tmp:
        columns = int(round(np.sqrt(n * 30 / 8)))
        wall, drawing = Path(tmp, "facade.ply"), Path(tmp, "lines.svg")
        wall.write_bytes(facade_mesh_ply(columns, int(round(n / columns))))
        drawing.write_bytes(facade_drawing())
        print(f"start: {_status_mib('VmRSS'):.0f} MiB", flush=True)
        try:
            app(["map", str(wall), str(drawing), "--width", "20", "-o", str(Path(tmp, "poses.h5"))])
        except SystemExit:
            pass
        recorder._event([])
        print(f"overall peak {recorder.overall:.0f} MiB, CPU {time.process_time() - recorder.cpu0:.1f} s")


if __name__ == "__main__":
    main(int(float(sys.argv[1])))
