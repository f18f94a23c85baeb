"""Every option's help shows its unit, no help text loses brackets to rich's markup, and
`railwear --help` imports none of the heavy libraries (lazy registration)."""

from __future__ import annotations

import re
import subprocess
import sys

import click
import pytest
import typer

from railwear import cli
from railwear.cli import app

# Options that carry a quantity; the unit is in parentheses, e.g. "(m)", "(N m; spec: -225)", "(1e6 s)".
UNIT = re.compile(r"\((?:[^()]*?[;,] )?(m|s|N m|1e6 s|m/s|W|N|rad|nodes|count|km|1)(?:[;,)][^()]*)?\)")
QUANTITY_TEXT_OPTIONS = {"--moments", "--times", "--orders", "--resource"}
# The commands of this part of the CLI (geometry/conicity/creep are checked with their own tests).
COMMANDS = [["run"], ["plot"], ["sweep"], ["sweep-study"], ["cosim", "vehicle"], ["cosim", "driver"],
            ["profile-wear"], ["profile-wear-vehicle"], ["profile-wear-export"], ["calibrate"],
            ["polygon", "spectrum"], ["polygon", "run"]]
STUDIES = ["fourier", "collection-window", "random-ground", "growth-spectrum", "polygonisation-map",
           "high-speed", "lateral", "curvature-flow"]
COMMANDS += [["study", name] for name in STUDIES]
COMMANDS += [[model, name] for model in ("wheelset", "vehicle") for name in ("stability", "simulate", "bifurcation",
                                                                              "curving")]


def _command(path: list[str]):
    group = typer.main.get_command(app)
    ctx = click.Context(group)
    for name in path:
        if isinstance(group, cli._LazyGroup) and name in cli._LAZY_COMMANDS:
            group.load(name)
        group = group.get_command(ctx, name)
        assert group is not None, path
    return group


def _quantity_options(command):
    """Options that carry a number (typer's own click classes: matched by duck typing)."""
    options = [p for p in command.params if p.param_type_name == "option" and not p.is_flag and p.name != "help"]
    assert options or command.name in ("fourier", "collection-window", "random-ground", "lateral",
                                       "curvature-flow", "plot"), command.name
    for param in options:
        numeric = param.type_descriptor.annotation in (float, int)
        if numeric or set(param.opts) & QUANTITY_TEXT_OPTIONS:
            yield param


def test_the_unit_check_sees_the_options():
    names = {p.opts[0] for p in _quantity_options(_command(["run"]))}
    assert names == {"--moment", "--final-time"}
    names = {p.opts[0] for p in _quantity_options(_command(["study", "growth-spectrum"]))}
    assert {"--moment", "--amplitude", "--warmup", "--window", "--nodes", "--orders"} <= names


@pytest.mark.parametrize("path", COMMANDS, ids=lambda p: " ".join(p))
def test_every_quantity_option_shows_its_unit(path):
    command = _command(path)
    for param in _quantity_options(command):
        assert UNIT.search(param.help or ""), f"{' '.join(path)} {param.opts[0]}: no unit in {param.help!r}"


@pytest.mark.parametrize("path", COMMANDS, ids=lambda p: " ".join(p))
def test_no_help_text_is_eaten_as_rich_markup(path):
    """rich takes [lowercase...] for a style tag and drops it: '[m]', '[s]', '[sweep]'."""
    command = _command(path)
    texts = [command.help or ""] + [getattr(p, "help", None) or "" for p in command.params]
    for text in texts:
        assert not re.search(r"(?<!\\)\[(?=[a-z#/@])", text), f"{' '.join(path)}: {text!r}"


def test_section_names_survive_in_the_rendered_help(runner):
    result = runner.invoke(app, ["sweep", "--help"])
    assert result.exit_code == 0
    assert "[sweep]" in result.output and "[[case]]" in result.output


def test_run_help_shows_units(runner):
    result = runner.invoke(app, ["run", "--help"])
    flat = "".join(ch for ch in result.output if not ch.isspace() and ch not in "│")  # undo rich's wrapping
    assert "(Nm;spec:-225)" in flat and "(1e6s;" in flat


def test_top_level_help_imports_no_heavy_library():
    code = ("import sys\nsys.argv = ['railwear', '--help']\nfrom railwear.cli import app\n"
            "try:\n    app()\nexcept SystemExit:\n    pass\n"
            "heavy = ['numba', 'xarray', 'matplotlib', 'dask', 'distributed', 'scipy', 'pandas', 'pydantic']\n"
            "sys.stderr.write(' '.join(m for m in heavy if m in sys.modules))\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0
    assert done.stderr.strip() == ""
    assert "run" in done.stdout and "study" in done.stdout


def test_lazy_table_matches_the_commands():
    """The one-line help in cli._LAZY_COMMANDS is the command's own (its first words), and the
    table names every command the modules register."""
    group = typer.main.get_command(app)
    for name in cli._LAZY_COMMANDS:
        group.load(name)
    for name, (_, text) in cli._LAZY_COMMANDS.items():
        real = group.commands[name]
        assert (real.help or "").split()[:6] == text.split()[:6], name
    registered = typer.Typer()
    for module in cli._COMMAND_MODULES:
        __import__(module, fromlist=["register"]).register(registered)
    assert set(typer.main.get_group(registered).commands) <= set(cli._LAZY_COMMANDS)
