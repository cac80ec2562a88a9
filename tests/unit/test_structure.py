"""The code's shape, read from its syntax trees: no import cycle of any length (imports at module
level, inside functions, or by a string naming the module), no function longer than the
project's limit, and no function of high cyclomatic complexity."""

from __future__ import annotations

import ast
import functools
import re
from pathlib import Path

import pytest

import ssk_cli

ROOT = Path(ssk_cli.__file__).parent
#: lines of the longest function allowed (a function that does not fit a screen is split)
MAX_FUNCTION_LINES = 80
#: the highest cyclomatic complexity allowed: radon's rank D ends at 30 (E: 31-40, F: above)
MAX_COMPLEXITY = 30
#: a module named by a string: importlib.import_module("ssk_cli.x.y") or a registry's "ssk_cli.x.y:function"
DYNAMIC = re.compile(r"^ssk_cli(\.\w+)+(:\w+)?$")


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


@functools.lru_cache(maxsize=1)
def _parsed():
    return [(path, _module_name(path), ast.parse(path.read_text(), filename=str(path)))
            for path in sorted(ROOT.rglob("*.py"))]


def _sources():
    yield from _parsed()


def _imports(name: str, is_package: bool, tree: ast.AST, modules: set[str]) -> set[str]:
    """ssk_cli modules imported anywhere in ``tree`` (``from pkg import module`` counts the module;
    a string constant naming a module counts too)."""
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
        elif isinstance(node, ast.Constant) and isinstance(node.value, str) and DYNAMIC.match(node.value):
            target = node.value.split(":")[0]
            if target in modules:
                out.add(target)
    out.discard(name)
    return out


def import_graph() -> dict[str, set[str]]:
    sources = list(_sources())
    modules = {name for _, name, _ in sources}
    return {name: _imports(name, path.name == "__init__.py", tree, modules) for path, name, tree in sources}


def _related(a: str, b: str) -> bool:
    """a package and a module inside it (importing a submodule runs its package: no cycle to report)."""
    return a.startswith(b + ".") or b.startswith(a + ".")


def import_cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan's algorithm, iterative),
    each sorted; edges between a package and its own modules are left out."""
    index, low, on_stack, stack, out = {}, {}, set(), [], []
    counter = [0]

    def visit(root: str) -> None:
        work = [(root, iter(sorted(graph.get(root, ()))))]
        index[root] = low[root] = counter[0]
        counter[0] += 1
        stack.append(root)
        on_stack.add(root)
        while work:
            node, children = work[-1]
            advanced = False
            for child in children:
                if _related(node, child):
                    continue
                if child not in index:
                    index[child] = low[child] = counter[0]
                    counter[0] += 1
                    stack.append(child)
                    on_stack.add(child)
                    work.append((child, iter(sorted(graph.get(child, ())))))
                    advanced = True
                    break
                if child in on_stack:
                    low[node] = min(low[node], index[child])
            if advanced:
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[node])
            if low[node] == index[node]:
                component = []
                while True:
                    member = stack.pop()
                    on_stack.discard(member)
                    component.append(member)
                    if member == node:
                        break
                if len(component) > 1:
                    out.append(sorted(component))

    for name in sorted(graph):
        if name not in index:
            visit(name)
    return sorted(out)


def test_the_import_reader_sees_relative_and_function_level_imports():
    graph = import_graph()
    assert "ssk_cli.artifacts" in graph["ssk_cli.sim.run"]          # from .. import artifacts as A
    assert "ssk_cli.sim.world" in graph["ssk_cli.sim.run"]          # inside a function
    assert "ssk_cli.surface.smooth" in graph["ssk_cli.surface.cloud"]  # from . import smooth as S
    assert "ssk_cli.sim.export_run" in graph["ssk_cli.cli.exporters"]  # a registry's "module:function"


def test_the_cycle_finder_finds_loops_of_any_length():
    """An independent truth: hand-made graphs whose loops are known."""
    three = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert import_cycles(three) == [["a", "b", "c"]]
    two_loops = {"a": {"b"}, "b": {"a"}, "c": {"d"}, "d": {"e"}, "e": {"c", "a"}}
    assert import_cycles(two_loops) == [["a", "b"], ["c", "d", "e"]]
    assert import_cycles({"a": {"b"}, "b": {"c"}, "c": set()}) == []
    assert import_cycles({"p": {"p.m"}, "p.m": {"p"}}) == []      # a package and its own module
    long = {f"m{k}": {f"m{(k + 1) % 12}"} for k in range(12)}
    assert import_cycles(long) == [sorted(long)]


def test_no_import_cycles():
    cycles = import_cycles(import_graph())
    assert not cycles, f"modules importing each other in a loop: {cycles}"


def long_functions(limit: int = MAX_FUNCTION_LINES) -> list[str]:
    out = []
    for _path, name, tree in _sources():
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


def complex_functions(limit: int = MAX_COMPLEXITY) -> list[str]:
    """Functions whose cyclomatic complexity (radon's measure) exceeds ``limit``."""
    from radon.complexity import cc_visit

    out = []
    for path, name, _ in _sources():
        for block in cc_visit(path.read_text()):
            if block.complexity > limit:
                out.append(f"{name}.{block.name} (complexity {block.complexity})")
    return out


def test_no_function_is_rated_e_or_f_for_complexity():
    pytest.importorskip("radon", reason="radon (a test extra) measures cyclomatic complexity")
    assert not complex_functions(), complex_functions()


def test_the_complexity_measure_counts_branches():
    pytest.importorskip("radon", reason="radon (a test extra) measures cyclomatic complexity")
    from radon.complexity import cc_visit

    branches = "def f(x):\n" + "".join(f"    if x == {k}:\n        return {k}\n" for k in range(40)) + "    return -1\n"
    assert cc_visit(branches)[0].complexity == 41


def skips_without_a_reason(root: Path = ROOT.parent / "tests") -> list[str]:
    """``pytest.skip()``, ``pytest.importorskip()``, ``pytest.mark.skip``/``skipif`` under ``root``
    that do not say why (a skip the summary cannot explain)."""
    out = []
    for path in sorted(root.rglob("*.py")):
        tree = ast.parse(path.read_text(), filename=str(path))
        called = {id(n.func) for n in ast.walk(tree) if isinstance(n, ast.Call)}
        for node in ast.walk(tree):
            if id(node) in called:
                continue                     # the Call itself is looked at
            target = node.func if isinstance(node, ast.Call) else node
            if not isinstance(target, ast.Attribute) or target.attr not in ("skip", "importorskip", "skipif"):
                continue
            base = ast.unparse(target.value)
            if base not in ("pytest", "pytest.mark"):
                continue
            keywords = {k.arg for k in node.keywords} if isinstance(node, ast.Call) else set()
            given = "reason" in keywords or "msg" in keywords or (
                target.attr == "skip" and isinstance(node, ast.Call) and node.args)
            if not given:
                out.append(f"{path.relative_to(root.parent)}:{node.lineno} {base}.{target.attr}")
    return out


def test_every_skip_says_why():
    assert not skips_without_a_reason(), skips_without_a_reason()


def test_the_skip_reader_sees_a_bare_skip(tmp_path):
    (tmp_path / "test_x.py").write_text("import pytest\npytest.importorskip('rosbags')\n"
                                        "@pytest.mark.skip\ndef test_a(): pass\n"
                                        "@pytest.mark.skipif(True, reason='why')\ndef test_b(): pytest.skip('why')\n")
    assert [line.split(" ")[1] for line in skips_without_a_reason(tmp_path)] == ["pytest.importorskip",
                                                                                "pytest.mark.skip"]


#: the core modules that may open files, each for the reason docs/architecture.md gives
#: ("Where file I/O happens"); the CLI (ssk_cli/cli) reads and writes as it needs
FILE_IO = {"ssk_cli.artifacts.store", "ssk_cli.files", "ssk_cli.robot.ik", "ssk_cli.robot.reach", "ssk_cli.robot.cache",
           "ssk_cli.robot.cell", "ssk_cli.robot.lift", "ssk_cli.surface.scanners", "ssk_cli.plan.export_ros",
           "ssk_cli.view.document", "ssk_cli.robot.embedded"}
_FILE_CALLS = {"read_text", "write_text", "read_bytes", "write_bytes", "TemporaryDirectory", "NamedTemporaryFile",
               "mkstemp", "mkdtemp", "replace", "rename", "unlink", "rmtree"}


def modules_opening_files() -> set[str]:
    """Core modules calling ``open()``, pathlib's read/write, tempfile or os/shutil's file moves."""
    out = set()
    for _, name, tree in _sources():
        if name.startswith("ssk_cli.cli"):
            continue
        for node in ast.walk(tree):
            if not isinstance(node, ast.Call):
                continue
            func = node.func
            if isinstance(func, ast.Name) and func.id == "open":
                out.add(name)
            elif isinstance(func, ast.Attribute) and func.attr in _FILE_CALLS:
                owner = ast.unparse(func.value)
                if func.attr in ("replace", "rename", "unlink", "rmtree") and owner not in ("os", "shutil"):
                    continue                     # str.replace, array.replace ...
                out.add(name)
    return out


def test_only_the_documented_core_modules_open_files():
    found = modules_opening_files()
    assert {"ssk_cli.plan.export_ros", "ssk_cli.view.document", "ssk_cli.files"} <= found   # the reader reads
    extra = sorted(found - FILE_IO)
    assert not extra, f"core modules opening files that docs/architecture.md does not name: {extra}"
    text = (ROOT.parent / "docs" / "architecture.md").read_text()
    for name in FILE_IO:
        assert f"`{name.removeprefix('ssk_cli.').replace('.', '/')}.py`" in text, name
