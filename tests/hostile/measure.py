"""Peak memory and time of each command of :data:`corpus.WORST` (``/usr/bin/time -v``), each run
under an address-space limit so that a runaway command stops there instead of taking the machine.

    python -m tests.hostile.measure [--limit-gb 3] [--root SOURCE_TREE]
"""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
import tempfile
from pathlib import Path

from .corpus import GOLDEN, WORST, write_inputs


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--limit-gb", type=float, default=3.0)
    ap.add_argument("--root", default=str(Path(__file__).resolve().parents[2]),
                    help="source tree whose ssk_cli is measured")
    ap.add_argument("--only", default="")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp)
        write_inputs(d)
        limit_kb = int(args.limit_gb * 1024 * 1024)
        for name, argv, _ in WORST:
            if args.only and args.only not in name:
                continue
            cmd = [a.replace("{d}", str(d)).replace("{g}", str(GOLDEN)) for a in argv]
            shell = (f"ulimit -v {limit_kb}; exec /usr/bin/time -v {sys.executable} -m ssk_cli "
                     + " ".join(f"'{c}'" for c in cmd))
            proc = subprocess.run(["bash", "-c", shell], capture_output=True, text=True, cwd=args.root,
                                  timeout=900)
            rss = re.search(r"Maximum resident set size \(kbytes\): (\d+)", proc.stderr)
            wall = re.search(r"Elapsed \(wall clock\) time.*: (\S+)", proc.stderr)
            line = next((ln for ln in proc.stderr.splitlines() if ln.startswith("ssk:")), proc.stderr[-200:])
            code = re.search(r"Exit status: (\d+)", proc.stderr)
            print(f"{name:32s} exit {code[1] if code else '?':>3s}  peak {int(rss[1]) / 1024 if rss else -1:8.0f} MB  "
                  f"{wall[1] if wall else '?':>8s}  {line[:150]}", flush=True)


if __name__ == "__main__":
    main()
