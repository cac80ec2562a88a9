"""Every command's ``--help``: exits 0, and every option taking a value states its default and,
for physical quantities, its unit. The help text itself is parsed, as a user reads it."""

from __future__ import annotations

import re

import pytest
from typer.main import get_command
from typer.testing import CliRunner

from ssk_cli.cli import app

RUNNER = CliRunner(env={"COLUMNS": "120"})
COMMANDS = sorted(get_command(app).commands)

#: the unit a help text must name, per physical quantity (regex, case-sensitive where it matters)
UNIT = {
    "length": re.compile(r"metres?|\bm\b"),
    "speed": re.compile(r"\bm/s\b"),
    "angle": re.compile(r"degrees?|\bDEG\b"),
    "force": re.compile(r"newtons?|\bN\b"),
    "time": re.compile(r"seconds?|\bs\b"),
    "rate": re.compile(r"\bHz\b"),
}
#: the quantity an option's metavar announces
QUANTITY_BY_METAVAR = {
    "M": "length", "X,Y,Z": "length", "U,V": "length", "W,H": "length", "ZMIN,ZMAX": "length",
    "XMIN,XMAX,YMIN,YMAX,ZMIN,ZMAX": "length", "XY,YAW": "length", "X,Y,Z,NX,NY,NZ,D": "length", "X,Y,Z,ROLL,PITCH,YAW": "length", "M/S": "speed", "DEG": "angle", "HZ": "rate",
    "DURATION": "time",
}
#: options whose metavar alone does not tell (N is also a count, S also a number of deviations)
QUANTITY_BY_OPTION = {("simulate", "--force"): "force", ("cover", "--time-limit"): "time",
                     ("cover", "--pen-change-time"): "time"}
#: metavars of values without a physical unit (names, counts, ratios, choices)
UNITLESS_METAVARS = {"PATH", "EXT", "K", "N", "S", "F", "LINK", "URDF", "SCAN", "REACH", "COLSxROWS", "VIEW", "J",
                     "TEXT", "DPI", "SPEC", "<int range>", "ADDRESS", "NAME"}


def help_text(command: str) -> str:
    result = RUNNER.invoke(app, [command, "--help"])
    assert result.exit_code == 0, result.output
    return result.stdout


def parse_options(text: str) -> list[dict]:
    """The 'Options:' section as [{names, metavar, help}] (help with its wrapped lines joined)."""
    lines = text.split("Options:", 1)[1].splitlines()
    entries: list[dict] = []
    for line in lines:
        if re.match(r"^  -", line):
            name_col, _, rest = re.sub(r"^  ", "", line).partition("  ")
            entries.append({"name_col": name_col.strip(), "help": rest.strip()})
        elif line.strip() and entries:
            entries[-1]["help"] += " " + line.strip()
    for entry in entries:
        entry["help"] = entry["help"].strip()
        col = entry.pop("name_col")
        if " / " in col:  # --flag / --no-flag
            entry["names"], entry["metavar"] = [p.strip() for p in col.split(" / ")], None
            continue
        parts = col.split(", ")
        last, _, metavar = parts[-1].partition(" ")
        entry["names"] = parts[:-1] + [last]
        entry["metavar"] = metavar or None
    return entries


def test_parser_reads_a_known_help_text():
    """The parser itself, on a text whose entries are known (a wrapped help, a long metavar)."""
    text = ("Usage: x\n\nOptions:\n  -o, --output PATH     out file; '-' = stdout\n"
            "  --crop XMIN,XMAX,YMIN,YMAX,ZMIN,ZMAX\n                        keep this box, metres\n"
            "                        (default: all)\n  --fit                 fit it\n"
            "  --smooth / --no-smooth  smooth  [default: smooth]\n  --seed <int range>    seed  [default: 0]\n")
    entries = parse_options(text)
    assert [e["names"] for e in entries] == [["-o", "--output"], ["--crop"], ["--fit"],
                                             ["--smooth", "--no-smooth"], ["--seed"]]
    assert [e["metavar"] for e in entries] == ["PATH", "XMIN,XMAX,YMIN,YMAX,ZMIN,ZMAX", None, None, "<int range>"]
    assert entries[1]["help"] == "keep this box, metres (default: all)"


def test_every_stage_of_the_spec_is_a_command():
    spec = {"strokes", "sample", "pattern", "surface", "canvas", "unwrap", "place", "map", "reach", "cover",
            "simulate", "info", "render", "export"}
    assert spec <= set(COMMANDS)


def test_top_level_help():
    result = RUNNER.invoke(app, ["--help"])
    assert result.exit_code == 0
    for command in COMMANDS:
        assert re.search(rf"^\s+{command}\s", result.stdout, re.M), command


@pytest.mark.parametrize("command", COMMANDS)
def test_options_state_defaults_and_units(command):
    entries = parse_options(help_text(command))
    names = {n for e in entries for n in e["names"]}
    assert {"--debug", "--help"} <= names, f"{command}: every command has --debug"
    problems = []
    for entry in entries:
        option = entry["names"][-1]
        metavar, text = entry["metavar"], entry["help"]
        if metavar is None:  # a flag: off unless given
            continue
        if not re.search(r"default|\[required\]|omitted", text, re.I):
            problems.append(f"{option} {metavar}: no default stated")
        quantity = QUANTITY_BY_OPTION.get((command, option)) or QUANTITY_BY_METAVAR.get(metavar)
        if quantity is None:
            if metavar not in UNITLESS_METAVARS and "|" not in metavar:
                problems.append(f"{option} {metavar}: unknown metavar, classify it in this test")
            continue
        if not UNIT[quantity].search(text):
            problems.append(f"{option} {metavar}: a {quantity} without its unit")
    assert not problems, f"ssk {command} --help: " + "; ".join(problems)


@pytest.mark.parametrize("command", ["sample", "reach", "cover", "simulate", "place"])
def test_numeric_defaults_in_help_match_the_code(command):
    """A default the help states as a number is the value the option really has."""
    cmd = get_command(app).commands[command]
    entries = {e["names"][-1]: e["help"] for e in parse_options(help_text(command))}
    checked = 0
    for param in cmd.params:
        if (param.param_type_name != "option" or getattr(param, "is_flag", False)
                or isinstance(param.default, bool) or not isinstance(param.default, (int, float))):
            continue
        text = entries[param.opts[-1]]
        stated = re.findall(r"default:?\s*\[?(?:default:\s*)?(-?\d+(?:\.\d+)?(?:e-?\d+)?)", text)
        assert stated, f"{param.opts[-1]}: {text}"
        assert all(float(s) == pytest.approx(float(param.default)) for s in stated), (param.opts[-1], stated)
        checked += 1
    assert checked >= 2
