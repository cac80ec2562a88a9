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
