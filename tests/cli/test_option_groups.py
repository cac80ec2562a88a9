"""OptionGroup: options declared once, put into a command's signature by a decorator and
handed to it as one dict (as vpype's decorators do); the real commands that share a group list
the same flags with the same help."""

from __future__ import annotations

import typer

from ssk_cli.options import spec_of
from typer.testing import CliRunner

from ssk_cli.cli import app as ssk_app
from ssk_cli.cli.common import OptionGroup
from ssk_cli.drawing.options import DrawingOptions
from ssk_cli.surface.options import LoadingOptions, PlaceOptions

GROUP = OptionGroup(size=(float, typer.Option(1.0, "--size", metavar="M", help="how big")),
                    flat=(bool, typer.Option(False, "--flat", help="no depth")))


def _tiny_app():
    app = typer.Typer()

    @app.command()
    @GROUP.into("shape")
    def draw(name: str = typer.Argument(...), shape: dict = None, loud: bool = typer.Option(False, "--loud")):
        typer.echo(f"{name} {shape} {loud}")

    return app


def test_a_group_reaches_the_command_as_one_dict_and_lists_where_declared():
    runner = CliRunner()
    result = runner.invoke(_tiny_app(), ["wall", "--size", "2.5", "--flat", "--loud"])
    assert result.exit_code == 0, result.output
    assert result.output.strip() == "wall {'size': 2.5, 'flat': True} True"
    assert runner.invoke(_tiny_app(), ["wall"]).output.strip() == "wall {'size': 1.0, 'flat': False} False"
    help_text = runner.invoke(_tiny_app(), ["--help"]).output
    assert help_text.index("--size") < help_text.index("--flat") < help_text.index("--loud")


def _option_help(command_name: str) -> dict[str, tuple]:
    """keyword → (flags, help) of a real ssk command's options, read from its click command."""
    command = typer.main.get_command(ssk_app).commands[command_name]
    return {p.name: (tuple(p.opts) + tuple(p.secondary_opts), p.help) for p in command.params
            if p.param_type_name == "option"}


def test_commands_sharing_a_group_list_the_same_flags_with_the_same_help():
    for group, commands in ((DrawingOptions, ("strokes", "map")), (LoadingOptions, ("surface", "unwrap", "map")),
                            (PlaceOptions, ("place", "map"))):
        helps = [_option_help(name) for name in commands]
        for keyword in (field.name for field in group.fields() if spec_of(field).flag):  # flagless: set by the CLI
            assert all(keyword in h for h in helps), (keyword, commands)
            assert len({h[keyword] for h in helps}) == 1, (keyword, commands)
