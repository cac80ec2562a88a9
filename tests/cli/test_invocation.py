"""Per-invocation CLI state: `--debug` and `-q` declared once (on the group, given to every
command), and nothing of one command line left behind for the next one in the same process."""

from __future__ import annotations

import warnings

import pytest
import typer.main
from typer.testing import CliRunner

from ssk_cli.cli import app
from ssk_cli.errors import SskWarning
from tests.golden.pipeline import GOLDEN

RUNNER = CliRunner(env={"SSK_DEBUG": None})


def _params_named(command, name):
    return [p for p in command.params if p.name == name]


def test_debug_and_quiet_are_declared_once_and_reach_every_command():
    group = typer.main.get_command(app)
    assert {"--debug", "-q", "--quiet"} <= {o for p in group.params for o in p.opts}
    for name, command in group.commands.items():
        for option in ("debug", "quiet"):
            params = _params_named(command, option)
            assert len(params) == 1, f"{name}: {option} {len(params)} times"
            assert not params[0].expose_value, f"{name}: --{option} reaches the command as a parameter"


@pytest.mark.parametrize("argv", [["--debug", "sample", "missing.h5"], ["sample", "missing.h5", "--debug"]])
def test_debug_before_or_after_the_command_shows_the_traceback(argv, tmp_path):
    result = RUNNER.invoke(app, [*argv, "-o", str(tmp_path / "p.h5")])
    assert result.exit_code == 2
    assert "Traceback" in result.stderr and result.stderr.rstrip().splitlines()[-1].startswith("ssk: error:")


def test_without_debug_one_error_line():
    result = RUNNER.invoke(app, ["sample", "missing.h5", "-o", "p.h5"])
    assert result.exit_code == 2 and "Traceback" not in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1


@pytest.mark.parametrize("where", ["before", "after"])
def test_quiet_before_or_after_the_command_drops_the_summary(where, tmp_path):
    out = tmp_path / "points.h5"
    args = ["sample", str(GOLDEN / "strokes.h5"), "-o", str(out)]
    result = RUNNER.invoke(app, ["-q", *args] if where == "before" else [*args, "-q"])
    assert result.exit_code == 0 and out.exists()
    assert result.stderr.strip() == ""
    loud = RUNNER.invoke(app, args)
    assert loud.exit_code == 0 and loud.stderr.startswith("ssk: ")


def test_one_command_line_leaves_nothing_for_the_next(tmp_path):
    """An input of one invocation may be the output of the next one in the same process (the
    set of inputs was a module global), -q does not stick, and warnings.showwarning is back."""
    before = warnings.showwarning
    strokes = tmp_path / "strokes.h5"
    strokes.write_bytes((GOLDEN / "strokes.h5").read_bytes())
    first = RUNNER.invoke(app, ["sample", str(strokes), "-o", str(tmp_path / "p.h5"), "-q"])
    assert first.exit_code == 0
    second = RUNNER.invoke(app, ["sample", str(GOLDEN / "strokes.h5"), "-o", str(strokes)])
    assert second.exit_code == 0, second.stderr
    assert second.stderr.startswith("ssk: "), "the summary line of the second command"
    assert warnings.showwarning is before
    with pytest.warns(SskWarning):                 # outside a command, warnings are Python's again
        warnings.warn("plain", SskWarning)
