"""The analysis commands are written once (railwear.analysis.commands) and registered on every
model's group: the wheelset's and the vehicle's commands take the same options, and each
model's adapter offers everything the commands use."""

from __future__ import annotations

import typing

import pytest
import typer

from railwear.analysis.commands import COMMANDS, Analyses
from railwear.cli import app

NAMES = ("stability", "simulate", "bifurcation", "curving")


def _group(name: str):
    group = typer.main.get_command(app)
    group.load(name)
    return group.commands[name]


def test_every_model_group_has_the_four_analyses_with_the_same_options():
    wheelset, vehicle = _group("wheelset"), _group("vehicle")
    assert set(NAMES) == set(COMMANDS) <= set(wheelset.commands) and set(NAMES) <= set(vehicle.commands)
    for name in NAMES:
        options = [[sorted(p.opts + p.secondary_opts) for p in group.commands[name].params]
                   for group in (wheelset, vehicle)]
        assert options[0] == options[1], name
        # the model's own texts: each names its own config and its own --set example
        assert "wheelset" in wheelset.commands[name].params[0].help
        assert "vehicle" in vehicle.commands[name].params[0].help


@pytest.mark.parametrize("module, name", [("railwear.wheelset.analysis_adapter", "WHEELSET"),
                                          ("railwear.vehicle.analysis_adapter", "VEHICLE")])
def test_each_adapter_offers_what_the_commands_use(module, name):
    adapter = getattr(__import__(module, fromlist=[name]), name)
    wanted = set(typing.get_type_hints(Analyses)) | {n for n in vars(Analyses) if not n.startswith("_")}
    missing = sorted(n for n in wanted if not hasattr(adapter, n))
    assert not missing, f"{name} lacks {missing}"
    assert set(adapter.help) == set(NAMES)
    assert adapter.name in adapter.example_config and adapter.max_speed > 0
