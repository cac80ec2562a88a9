"""Random valid-but-extreme option values for every command (issue 27): each command's declared
numeric options (read from the typer commands, not listed by hand: floats, ints and the
comma-separated number lists their metavars name) get 0, the smallest subnormal, 1e308,
negatives, inf, NaN, huge integers; on small fixture inputs the command must exit 0 with finite
outputs, or exit 2 with one line (never an internal error, never another exit)."""

from __future__ import annotations

import inspect
import json
import os
import re
import typing
from pathlib import Path

import numpy as np
import pytest
import typer
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ssk_cli import artifacts as A
from ssk_cli.cli import app

from .conftest import GOLDEN, one_line

G = str(GOLDEN)
#: command -> (argv of its small inputs with {d} = the output folder, output path); None output:
#: the command prints
FIXTURES = {
    "strokes": ([f"{G}/inputs/golden.svg"], "{d}/o.h5"),
    "sample": ([f"{G}/strokes.h5"], "{d}/o.h5"),
    "pattern": (["grid"], "{d}/o.svg"),
    "canvas": (["plane"], "{d}/o.ply"),
    "surface": ([f"{G}/wall.ply"], "{d}/o.h5"),
    "unwrap": ([f"{G}/surface.h5"], "{d}/o.h5"),
    "place": ([f"{G}/points.h5", f"{G}/uv.h5"], "{d}/o.h5"),
    "map": ([f"{G}/wall.ply", f"{G}/inputs/golden.svg"], "{d}/o.h5"),
    "cover": ([f"{G}/poses.h5", "--reach", f"{G}/reach.h5", "--no-ik", "--coverage", "slab"], "{d}/o.h5"),
    "render": ([f"{G}/plan.h5"], "{d}/o.png"),
    "export": ([f"{G}/plan.h5"], "{d}/o"),
    "info": ([f"{G}/run.h5"], None),
    "view": ([f"{G}/poses.h5"], "{d}/o.html"),
    "reach": (["--resolution", "0.2", "--z-range", "0.95,1.05", "--no-cache"], "{d}/o.h5"),
    "simulate": ([f"{G}/plan.h5"], "{d}/o.h5"),
}
#: minutes per example (physics, IK tables): run under -m slow
SLOW = {"reach", "simulate", "map"}

FLOATS = ["0", "5e-324", "1e-300", "1e-9", "-1", "-1e308", "1e308", "1e300", "inf", "-inf", "nan"]
INTS = ["0", "1", "-1", "2147483648", "9223372036854775807", "100000000000000000000000000000"]
_LIST = re.compile(r"^[A-Z]+(,[A-Z]+)+$")


def _numeric_options(name: str) -> list[tuple[str, str, int]]:
    """(flag, 'f' or 'i', count) of each numeric option command ``name`` declares."""
    command = typer.main.get_command(app).commands[name]
    signature = inspect.signature(command.callback)
    out = []
    for param in command.params:
        if param.param_type_name != "option" or param.is_flag or param.name in ("output",):
            continue
        annotation = signature.parameters[param.name].annotation
        if isinstance(annotation, str):  # postponed annotations: "Optional[float]", "int"
            words = set(re.findall(r"[A-Za-z_]+", annotation))
            kinds = tuple(t for t in (float, int, str, bool) if t.__name__ in words)
        else:
            kinds = typing.get_args(annotation) or (annotation,)
        flag = [o for o in param.opts if o.startswith("--")][0]
        if float in kinds:
            out.append((flag, "f", 1))
        elif int in kinds and bool not in kinds:
            out.append((flag, "i", 1))
        elif str in kinds and param.metavar and _LIST.match(param.metavar):
            out.append((flag, "f", param.metavar.count(",") + 1))
    return out


OPTIONS = {name: _numeric_options(name) for name in FIXTURES}


def test_every_command_is_covered_and_has_options():
    commands = set(typer.main.get_command(app).commands)
    assert commands - set(FIXTURES) <= {"localize"}, commands - set(FIXTURES)  # localize: tests/cli
    assert sum(len(v) for v in OPTIONS.values()) > 40, OPTIONS


def _finite_output(out: Path) -> None:
    """The output exists and holds finite numbers only (artifacts validate; text has no nan/inf)."""
    assert out.exists(), f"exit 0 but no {out.name}"
    files = sorted(out.iterdir()) if out.is_dir() else [out]
    for f in files:
        if f.suffix == ".h5":
            A.load(f)
        elif f.suffix == ".ply":
            import trimesh

            mesh = trimesh.load(f, process=False)
            points = mesh.vertices if hasattr(mesh, "vertices") else np.asarray(mesh)
            assert np.all(np.isfinite(points)), f.name
        elif f.suffix == ".png":
            assert f.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        elif f.suffix in (".json", ".csv", ".svg"):
            text = f.read_text().lower()
            assert not re.search(r"\b(nan|-?inf|infinity)\b", text), f"non-finite number in {f.name}"
            if f.suffix == ".json":
                json.loads(f.read_text(), parse_constant=lambda c, f=f: pytest.fail(f"{c} in {f.name}"))


def _check(name: str, ssk, chosen: list[tuple[str, str]]) -> None:
    inputs, output = FIXTURES[name]
    argv = [name, *inputs]
    for flag, value in chosen:
        argv += [flag, value]
    if output is not None:
        argv += ["-o", output]
    proc = ssk(*argv)
    if proc.returncode == 0:
        if output is not None:
            _finite_output(Path(output.replace("{d}", str(ssk.root))))
        else:
            text = proc.stdout.decode()
            assert not re.search(r"\bnan\b|\binf\b", text.lower()), text[-300:]
        return
    line = one_line(proc)
    assert "internal error" not in line, (argv, line)


def _values(name: str):
    options = OPTIONS[name]

    def value(option):
        flag, kind, count = option
        pool = FLOATS if kind == "f" else INTS
        return st.lists(st.sampled_from(pool), min_size=count, max_size=count).map(
            lambda vs: (flag, ",".join(vs)))

    return st.lists(st.sampled_from(options), min_size=1, max_size=min(2, len(options)),
                    unique_by=lambda o: o[0]).flatmap(lambda picked: st.tuples(*[value(o) for o in picked]))


QUICK = [n for n in FIXTURES if n not in SLOW and OPTIONS[n]]
#: examples per command (SSK_PROPS_EXAMPLES raises it for a longer search)
EXAMPLES = int(os.environ.get("SSK_PROPS_EXAMPLES", "6"))


@pytest.mark.parametrize("name", QUICK)
def test_extreme_option_values_exit_0_with_finite_output_or_one_line(name, tmp_path_factory):
    from tests.cli.test_sweep import Ssk

    @settings(max_examples=EXAMPLES, deadline=None, suppress_health_check=[HealthCheck.too_slow],
              derandomize=True, database=None)
    @given(chosen=_values(name))
    def run(chosen):
        _check(name, Ssk(tmp_path_factory.mktemp(name)), list(chosen))

    run()


@pytest.mark.slow  # physics and reach tables: up to a minute per example
@pytest.mark.parametrize("name", sorted(SLOW))
def test_extreme_option_values_of_the_slow_commands(name, tmp_path_factory, warm_cache):
    from tests.cli.test_sweep import Ssk

    @settings(max_examples=4, deadline=None, suppress_health_check=[HealthCheck.too_slow],
              derandomize=True, database=None)
    @given(chosen=_values(name))
    def run(chosen):
        ssk = Ssk(tmp_path_factory.mktemp(name))
        if name == "reach":     # the stock 3-D table (built once per run); other pens, seeds, safeties: computed
            warm_cache(ssk.root / "cache")
        _check(name, ssk, list(chosen))

    run()
