"""The README's `ssk` command lines (its ```sh blocks) run as written, in order, in an empty folder."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

from tests.conftest import ROOT


def readme_commands(text: str) -> list[str]:
    """The lines of the README's ```sh blocks that start with `ssk `, comments dropped."""
    commands = []
    for block in re.findall(r"^```sh\n(.*?)^```", text, re.S | re.M):
        for line in block.splitlines():
            line = re.sub(r"\s+#.*$", "", line).strip()
            if line.startswith("ssk "):
                commands.append(line)
    return commands


def test_readme_examples_run_as_written(tmp_path, warm_cache):
    commands = readme_commands((ROOT / "README.md").read_text(encoding="utf-8"))
    assert len(commands) >= 10, commands
    work = tmp_path / "fresh"
    work.mkdir()
    bindir = str(Path(sys.executable).parent)          # the venv's `ssk`
    env = {**os.environ, "PATH": bindir + os.pathsep + os.environ.get("PATH", ""),
           # a cache of its own holding the stock 3-D reach table (built once per test run): the
           # commands run as written, only the table's 20 s of CPU are not paid again here
           "SSK_CACHE": str(warm_cache(tmp_path / "cache")), "SSK_PROGRESS_INTERVAL": "60"}
    for command in commands:
        proc = subprocess.run(["bash", "-o", "pipefail", "-c", command], cwd=work, env=env, capture_output=True,
                              timeout=600)
        assert proc.returncode == 0, f"README command failed ({proc.returncode}): {command}\n{proc.stderr.decode()}"
        for target in re.findall(r"-o (\S+)", command):
            assert (work / target).exists(), f"{command} did not write {target}"
        if command.startswith("ssk info"):
            assert "provenance" in proc.stdout.decode(), proc.stdout.decode()
