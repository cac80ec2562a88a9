"""A real browser for tests: Debian's headless Chromium loads a page, returns its DOM and a
screenshot. WebGL runs on SwiftShader (software), so no GPU is needed."""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
from pathlib import Path

import pytest

NAMES = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")
FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
         "--disable-background-networking", "--disable-component-update", "--disable-sync", "--no-first-run",
         "--enable-logging=stderr", "--v=0")


def find_chromium() -> str:
    """The Chromium binary; without one the test fails under CI (CI=true) and is skipped, saying
    so loudly, elsewhere."""
    for name in (os.environ.get("SSK_CHROMIUM"), *NAMES):
        path = name and shutil.which(name)
        if path:
            return path
    message = ("NO BROWSER: the HTML viewer was NOT tested in a browser; install Debian's chromium "
               "(apt-get install -y chromium; .ci/run does) or set SSK_CHROMIUM")
    if os.environ.get("CI", "").lower() in ("1", "true", "yes"):
        pytest.fail(message)
    pytest.skip(message)


def load(chromium: str, page: Path, screenshot: Path, *, size=(1000, 700), budget_ms: int = 4000,
         timeout: float = 120) -> tuple[str, str]:
    """(DOM after the page ran, browser stderr) of ``page``; its screenshot is written to
    ``screenshot``. Only file:// is loaded: the page must not need the network."""
    with tempfile.TemporaryDirectory(prefix="ssk-chromium-") as profile:
        proc = subprocess.run([chromium, *FLAGS, f"--user-data-dir={profile}", f"--window-size={size[0]},{size[1]}",
                               f"--virtual-time-budget={budget_ms}", f"--screenshot={screenshot}", "--dump-dom",
                               page.resolve().as_uri()],
                              capture_output=True, timeout=timeout, cwd=profile)
    return proc.stdout.decode(errors="replace"), proc.stderr.decode(errors="replace")
