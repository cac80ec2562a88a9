"""Core messages name parameters as `keyword`; the CLI shows the flag the user typed."""

from __future__ import annotations

from ssk_cli.errors import name_options


def test_python_callers_see_the_keyword():
    assert name_options("raise `max_spacing` or give `width`") == "raise max_spacing or give width"


def test_flags_replace_keywords_the_mapping_knows():
    flags = {"max_spacing": "--max-spacing", "no_smooth": "--no-smooth"}
    assert name_options("raise `max_spacing`; try `no_smooth`, `other`", flags) == \
        "raise --max-spacing; try --no-smooth, other"


def test_the_cli_maps_a_core_keyword_to_its_flag():
    """The group maps this command's options (and, failing that, another command's) to flags."""
    from ssk_cli.cli.common import _flags_of, app
    import typer

    group = typer.main.get_command(app)
    flags = _flags_of(group.commands["sample"])
    assert flags["max_spacing"] == "--max-spacing" and flags["tolerance"] == "--tolerance"
    surface = _flags_of(group.commands["surface"])
    assert surface.get("no_smooth") == "--no-smooth"


def test_simulate_checks_its_options_in_the_core_for_python_callers_too():
    """The CLI and the Python API refuse the same values with the same check (force above 50 N
    was refused by the CLI only): SimOptions.check, which simulate and the CLI both run."""
    import pytest

    from ssk_cli.errors import UsageError
    from ssk_cli.sim.options import SimOptions
    from ssk_cli.sim.run import simulate

    ok = dict(controller="impedance", force=2.5, speed=0.05, offset=0.05, perturb=0.0, rate=1000.0)
    SimOptions(**ok).check()
    for bad in ({"force": 60.0}, {"speed": 0.6}, {"offset": 0.0}, {"rate": 10.0}, {"perturb": -1.0},
                {"controller": "foo"}, {"force": float("nan")}):
        with pytest.raises(UsageError, match="`" + next(iter(bad)) + "`"):
            SimOptions(**{**ok, **bad}).check()
        with pytest.raises(UsageError, match="`" + next(iter(bad)) + "`"):
            simulate(None, **{**ok, **bad})          # refused before the plan is looked at
    with pytest.raises(UsageError, match="`perturb` or `true_surface`"):
        simulate(None, **{**ok, "perturb": 0.01}, true_surface=object())
