"""Which ssk_cli packages may import which (docs/architecture.md, "Layers").

Read from the source with ``ast`` (imports inside functions count too), so the rule cannot
drift from the code: a new import across layers fails here with the edge that broke it.
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2] / "ssk_cli"

FOUNDATION = {"errors", "tolerances", "geometry", "files", "artifacts", "progress", "words", "options", "__version__"}
#: package -> the packages it may import (besides itself and the foundation)
ALLOWED = {
    "drawing": set(),
    "surface": set(),
    "robot": set(),
    "plan": {"robot"},
    "sim": {"robot", "plan", "surface"},
    "render": {"drawing", "surface", "robot", "plan", "sim"},
    "view": {"drawing", "surface", "robot", "plan", "sim", "render"},
    "cli": {"drawing", "surface", "robot", "plan", "sim", "render", "view"},
    "__main__": {"cli"},
}


def _package(path: Path) -> str:
    rel = path.relative_to(ROOT)
    return rel.parts[0] if len(rel.parts) > 1 else rel.stem


def _targets(path: Path) -> set[str]:
    """First-level ssk_cli names that ``path`` imports."""
    rel = path.relative_to(ROOT)
    out = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom):
            if node.level == 0:
                if not (node.module or "").startswith("ssk_cli"):
                    continue
                parts = node.module.split(".")[1:]
            else:
                base = list(rel.parts[:-1])
                base = base[:len(base) - (node.level - 1)] if node.level > 1 else base
                parts = base + (node.module.split(".") if node.module else [])
            out |= {parts[0]} if parts else {a.name for a in node.names}
        elif isinstance(node, ast.Import):
            out |= {a.name.split(".")[1] for a in node.names if a.name.startswith("ssk_cli.")}
    return out


def edges() -> dict[str, set[str]]:
    graph: dict[str, set[str]] = {}
    for path in ROOT.rglob("*.py"):
        pkg = _package(path)
        graph.setdefault(pkg, set()).update(t for t in _targets(path) if t != pkg)
    return graph


def test_packages_import_only_their_lower_layers():
    bad = []
    for pkg, targets in sorted(edges().items()):
        allowed = FOUNDATION | ALLOWED.get(pkg, set())
        if pkg in FOUNDATION:
            allowed = FOUNDATION          # the foundation imports no stage
        bad += [f"{pkg} -> {t}" for t in sorted(targets - allowed)]
    assert not bad, "imports across layers: " + ", ".join(bad)


def test_nothing_but_the_entry_point_imports_the_cli():
    assert [p for p, t in edges().items() if "cli" in t and p != "__main__"] == []


def test_the_reader_sees_relative_and_nested_imports(tmp_path):
    """Self-check of :func:`_targets` on the real tree: sim imports plan inside a function."""
    assert "plan" in edges()["sim"] and "robot" in edges()["plan"]
