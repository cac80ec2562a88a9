"""Stage options declared once (ssk_cli/options.py): checks, and the CLI generated from them."""

import dataclasses
import inspect

import pytest
import typer.main

from ssk_cli.errors import UsageError
from ssk_cli.options import describe, spec_of
from ssk_cli.plan.options import CoverOptions

#: (options class, command name) of every command whose options are generated from a class
GENERATED = [(CoverOptions, "cover")]


def _click_command(name):
    from ssk_cli.cli import app

    return typer.main.get_command(app).commands[name]


@pytest.mark.parametrize("cls,name", GENERATED)
def test_the_cli_defaults_are_the_cores(cls, name):
    params = {p.name: p for p in _click_command(name).params}
    flagged = [f for f in cls.fields() if spec_of(f).flag]
    assert flagged, "no option of the class reaches the command line"
    for field in flagged:
        param = params[field.name]
        value = param.default
        if isinstance(field.default, tuple):
            value = None if value is None else tuple(float(v) for v in value.split(","))
        assert value == field.default, field.name
        assert spec_of(field).flag.split("/")[0] in param.opts
        assert param.help == spec_of(field).help


@pytest.mark.parametrize("cls,name", GENERATED)
def test_every_option_has_help_and_a_unit_where_it_is_a_length_or_time(cls, name):
    for row in describe(cls):
        assert row["help"], row["keyword"]
        if row["flag"] and row["metavar"] in ("M", "S", "M/S"):
            assert any(w in row["help"] for w in ("m,", "metres", "m/s", "seconds", "m (", ", m;")), row["keyword"]


def test_checks_name_the_option_and_parse_text():
    assert CoverOptions(lift="0,1").check().lift == (0.0, 1.0)
    assert CoverOptions(solver="ILP").check().solver == "ilp"
    cases = [({"solver": "lp"}, "`solver` must be greedy or ilp"),
             ({"candidates": 0}, r"`candidates` must lie in \[1, 200000\]"),
             ({"candidates": 2.5}, "`candidates` must be a whole number"),
             ({"speed": 0.0}, r"`speed` must lie in \(0, 0.5\]"),
             ({"model_error": float("nan")}, "`model_error` must be a finite number"),
             ({"time_limit": "60"}, "`time_limit` must be a number"),
             ({"lift": "0,x"}, "`lift` wants 2 finite numbers ZMIN,ZMAX"),
             ({"lift": (0.0, float("inf"))}, "`lift` must hold finite numbers"),
             ({"lift": (1.0, 0.5)}, "travel is empty"),
             ({"lift": (0.0, 1.0), "coverage": "slab"}, "`lift` needs `coverage` 3d"),
             ({"model_error": 0.05, "pen_lift": 0.03}, "`pen_lift` 0.03 m is below `model_error`"),
             ({"model_error": 0.5}, r"`pen_lift` must be a length in \(0, 0.5\] m, got 0.52")]
    for values, message in cases:
        with pytest.raises(UsageError, match=message):
            CoverOptions(**values).check()


def test_of_applies_overrides_and_refuses_unknown_keywords():
    base = CoverOptions(solver="ilp")
    assert CoverOptions.of(base, candidates=10) == dataclasses.replace(base, candidates=10)
    assert CoverOptions.of() == CoverOptions()
    with pytest.raises(TypeError):
        CoverOptions.of(base, no_such_option=1)


def test_plan_cover_declares_no_default_of_its_own():
    from ssk_cli.plan.cover import plan_cover

    parameters = inspect.signature(plan_cover).parameters
    assert list(parameters) == ["poses", "reach", "options", "seed", "overrides"]
    assert CoverOptions().parameters()["lift"] is None
    assert CoverOptions(lift=(0.0, 1.0)).parameters()["lift"] == [0.0, 1.0]
