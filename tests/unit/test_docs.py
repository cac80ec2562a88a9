"""docs/formats.md is generated from the artifact declarations and must match them."""

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_formats_doc_is_current():
    generated = subprocess.run([sys.executable, str(ROOT / "docs" / "make_formats.py")],
                               capture_output=True, text=True, check=True, cwd=ROOT).stdout
    current = (ROOT / "docs" / "formats.md").read_text()
    assert generated == current, "docs/formats.md is stale: run .venv/bin/python docs/make_formats.py > docs/formats.md"


def test_every_spec_name_documented():
    from ssk_cli import artifacts as A

    text = (ROOT / "docs" / "formats.md").read_text()
    for cls in A.KINDS.values():
        assert f"ssk.{cls.kind}/{cls.major}" in text
        for f in cls.fields_by_role("dataset") + cls.fields_by_role("attribute"):
            assert f"`{f.name}`" in text, f.name


def test_options_doc_is_current():
    """docs/options.md is generated from the stages' options classes (docs/make_options.py)."""
    generated = subprocess.run([sys.executable, str(ROOT / "docs" / "make_options.py")],
                               capture_output=True, text=True, check=True, cwd=ROOT).stdout
    current = (ROOT / "docs" / "options.md").read_text()
    assert generated == current, "docs/options.md is stale: run .venv/bin/python docs/make_options.py > docs/options.md"
    for flag in ("--model-error", "--offset", "--z-range", "--sensor-pose"):
        assert f"`{flag}`" in current
