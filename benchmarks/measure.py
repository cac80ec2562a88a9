"""Timing a command as a user runs it: in its own process, wall clock, CPU and peak memory.

A child forked from the benchmark process inherits its resident pages in its peak-RSS count
(Linux keeps the high-water mark across exec), so the command is started by a small launcher
process instead, which reports the command's own ``wait4`` usage.
"""

from __future__ import annotations

import json
import subprocess
import sys

_LAUNCHER = """
import json, os, subprocess, sys, time
start = time.perf_counter()
child = subprocess.Popen(sys.argv[1:], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
err = child.stderr.read()
_, status, usage = os.wait4(child.pid, 0)
print(json.dumps({"wall": time.perf_counter() - start, "cpu": usage.ru_utime + usage.ru_stime,
                  "peak_kib": usage.ru_maxrss, "code": os.waitstatus_to_exitcode(status),
                  "stderr": err.decode(errors="replace")[-4000:]}))
"""


def run_measured(command: list[str]) -> tuple[float, float, float]:
    """(wall s, CPU s of the process and its threads, peak resident MiB) of ``command`` run to
    completion in its own process; raises CalledProcessError when it fails."""
    out = subprocess.run([sys.executable, "-c", _LAUNCHER, *command], check=True, capture_output=True, text=True)
    result = json.loads(out.stdout.strip().splitlines()[-1])
    if result["code"]:
        raise subprocess.CalledProcessError(result["code"], command, stderr=result["stderr"])
    return result["wall"], result["cpu"], result["peak_kib"] / 1024.0
