"""The sweep and cosim commands: serial sweep end to end, and clear errors for bad input."""

from __future__ import annotations

import json

import xarray as xr
from typer.testing import CliRunner

from railwear.cli import app

runner = CliRunner()


def test_serial_sweep_writes_a_dataset_with_a_case_dimension(tmp_path):
    sweep = tmp_path / "s.toml"
    sweep.write_text('[base.surface]\nnodes = 64\n[base.outer]\nfinal_time = 0.05\n'
                     '[grid]\n"model.moment" = [-225.0, -400.0]\n')
    result = runner.invoke(app, ["sweep", str(sweep), "--out", str(tmp_path / "out"), "--workers", "0", "--quiet"])
    assert result.exit_code == 0, result.output
    with xr.open_dataset(tmp_path / "out" / "sweep.nc", engine="scipy") as dataset:
        assert dataset.sizes["case"] == 2
        assert list(dataset["param_model_moment"].values) == [-225.0, -400.0]
        # Round wheel speed v = sqrt(-M / (R0 c)) (spec): 30 and 40 m/s, to the trough's 1e-4.
        assert abs(float(dataset["speed"][1]) - 40.0) < 4e-3
    listing = json.loads((tmp_path / "out" / "cases.json").read_text())
    assert [c["status"] for c in listing] == ["ok", "ok"]


def test_bad_sweep_value_exits_2_naming_it(tmp_path):
    sweep = tmp_path / "s.toml"
    sweep.write_text('[grid]\n"model.moment" = [225.0]\n')
    result = runner.invoke(app, ["sweep", str(sweep), "--out", str(tmp_path / "out"), "--workers", "0"])
    assert result.exit_code == 2
    assert "model.moment" in result.output and "225.0" in result.output


def test_cosim_driver_needs_exactly_one_transport(tmp_path):
    result = runner.invoke(app, ["cosim", "driver", "benchmark", "--out", str(tmp_path / "o")])
    assert result.exit_code == 2 and "--exchange" in result.output


def test_cosim_driver_rejects_unknown_records(tmp_path):
    result = runner.invoke(app, ["cosim", "driver", "benchmark", "--exchange", str(tmp_path), "--records", "some"])
    assert result.exit_code == 2 and "some" in result.output
