"""The code's shape, read from its syntax trees: no two modules import each other (at module
level or inside functions) and no function is longer than the project's limit."""

from __future__ import annotations

import ast
from pathlib import Path

import ssk_cli

ROOT = Path(ssk_cli.__file__).parent
MAX_FUNCTION_LINES = 120


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _sources():
    for path in sorted(ROOT.rglob("*.py")):
        yield path, _module_name(path), ast.parse(path.read_text(), filename=str(path))


def _imports(name: str, is_package: bool, tree: ast.AST, modules: set[str]) -> set[str]:
    """ssk_cli modules imported anywhere in ``tree`` (``from pkg import module`` counts the module)."""
    package = name if is_package else name.rpartition(".")[0]
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names if a.name in modules)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[:len(base) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            for a in node.names:
                child = f"{target}.{a.name}"
                if child in modules:
                    out.add(child)
                elif target in modules:
                    out.add(target)
    out.discard(name)
    return out


def import_graph() -> dict[str, set[str]]:
    sources = list(_sources())
    modules = {name for _, name, _ in sources}
    return {name: _imports(name, path.name == "__init__.py", tree, modules) for path, name, tree in sources}


def test_the_import_reader_sees_relative_and_function_level_imports():
    graph = import_graph()
    assert "ssk_cli.artifacts" in graph["ssk_cli.sim.run"]          # from .. import artifacts as A
    assert "ssk_cli.sim.world" in graph["ssk_cli.sim.run"]          # inside a function
    assert "ssk_cli.surface.smooth" in graph["ssk_cli.surface.cloud"]  # from . import smooth as S


def test_no_two_modules_import_each_other():
    graph = import_graph()
    mutual = sorted({tuple(sorted((a, b))) for a, deps in graph.items() for b in deps
                     if a in graph.get(b, ()) and not (a.startswith(b + ".") or b.startswith(a + "."))})
    assert not mutual, f"modules importing each other: {mutual}"


def long_functions(limit: int = MAX_FUNCTION_LINES) -> list[str]:
    out = []
    for path, name, tree in _sources():
        for node in ast.walk(tree):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                length = node.end_lineno - node.lineno + 1
                if length > limit:
                    out.append(f"{name}.{node.name} ({length} lines)")
    return out


def test_no_function_is_longer_than_the_limit():
    assert not long_functions(), long_functions()


def test_the_length_check_measures_lines():
    tree = ast.parse("def f():\n" + "    x = 1\n" * 5)
    node = tree.body[0]
    assert node.end_lineno - node.lineno + 1 == 6
