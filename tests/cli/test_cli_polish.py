"""The command line reads well: a version, whole blurbs, each default said once, arguments in
capitals, the render views listed, `info` showing what `info --json` shows."""

from __future__ import annotations

import json
import re
import tomllib

from typer.main import get_command
from typer.testing import CliRunner

from ssk_cli.cli import app
from tests.conftest import ROOT, run_ssk
from tests.golden.pipeline import GOLDEN

RUNNER = CliRunner(env={"COLUMNS": "100"})
COMMANDS = get_command(app).commands


def test_version_is_the_packaged_one():
    proc = run_ssk("--version")
    version = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["version"]
    assert proc.returncode == 0 and proc.stdout.decode().strip() == f"ssk {version}"


def test_top_help_lists_whole_first_sentences():
    text = RUNNER.invoke(app, ["--help"]).output
    listing = " ".join(text.split("Commands:")[1].split())
    assert "..." not in listing
    for name in ("canvas", "strokes", "cover", "view"):
        doc = " ".join((COMMANDS[name].help or "").split())
        sentence = re.split(r"(?<!Figs)\.\s+(?=[A-Z(])", doc)[0].rstrip(".") + "."
        assert sentence in listing, (name, sentence)


def test_each_default_is_printed_once_and_arguments_are_capitals():
    for name in COMMANDS:
        raw = RUNNER.invoke(app, [name, "--help"]).output
        text = " ".join(raw.split())
        options = re.split(r"\s(?=--?[a-z])", text.split("Options:")[1])
        for option in options:
            assert not ("(default" in option and "[default" in option), (name, option)
        usage = raw.split("Usage: ssk ")[1].splitlines()[0].split()[1:]
        args = [a.strip("{}[]") for a in usage if a.strip("{}[].")]
        assert all(a == a.upper() for a in args), (name, usage[:4])


def test_render_help_lists_every_kinds_views():
    from ssk_cli.render import VIEWS

    text = " ".join(RUNNER.invoke(app, ["render", "--help"]).output.split())
    for kind, views in VIEWS.items():
        assert f"{kind}: {', '.join(views)}" in text, kind


def test_info_text_shows_the_parameters_json_shows():
    text = run_ssk("info", GOLDEN / "plan.h5", check=True).stdout.decode()
    data = json.loads(run_ssk("info", GOLDEN / "plan.h5", "--json", check=True).stdout)
    for key, value in data["provenance"]["parameters"].items():
        assert f"{key} = {json.dumps(value)}" in text, key


def test_summaries_say_one_layer_not_one_layers(tmp_path):
    svg = tmp_path / "one.svg"
    svg.write_text('<svg xmlns="http://www.w3.org/2000/svg" width="100" height="50" viewBox="0 0 100 50">'
                   '<path d="M 10 10 L 90 40" stroke="black"/></svg>')
    err = run_ssk("strokes", svg, "-o", tmp_path / "s.h5", check=True).stderr.decode()
    assert "1 stroke," in err and "1 layer," in err and "1 segment," in err, err
