"""`railwear wheelset simulate`: outputs with units, one-line errors with exit code 2."""

import numpy as np
import pytest
import xarray as xr
from typer.testing import CliRunner

from railwear.cli import app

runner = CliRunner()


def test_simulate_writes_results_and_figures(tmp_path):
    out = tmp_path / "run"
    result = runner.invoke(app, ["wheelset", "simulate", "configs/wheelset_textbook.toml", "--speed", "40",
                                 "--duration", "0.5", "--initial-lateral", "0.002", "--out", str(out)])
    assert result.exit_code == 0, result.output
    with xr.open_dataset(out / "results.nc") as ds:
        assert ds["time"].attrs["units"] == "s"
        assert ds["lateral_displacement"].attrs["units"] == "m"
        assert ds["yaw_angle"].attrs["units"] == "rad"
        assert ds["lateral_displacement"].values[0] == pytest.approx(0.002)
        assert ds["time"].values[-1] == pytest.approx(0.5)
        for name, unit in (("right_1_power", "W"), ("right_1_normal_force", "N"), ("right_1_creep_force_y", "N"),
                           ("right_1_creepage_x", "1"), ("right_1_wheel_position", "m"), ("left_y_over_q", "1")):
            assert ds[name].attrs["units"] == unit
        assert np.all(ds["power"].values >= 0)
        assert ds.attrs["outcome"] == "completed"
    for figure in ("time_series.png", "contact_points.png", "phase_portrait.png"):
        assert (out / "figures" / figure).stat().st_size > 1000


@pytest.mark.parametrize("args, message", [
    (["--speed", "-1"], "--speed = -1.0 is not allowed"),
    (["--duration", "0"], "--duration = 0.0 is not allowed"),
    (["--initial-lateral", "0.5"], "--initial-lateral = 0.5 is not allowed"),
    (["--speed", "300"], "--speed = 300.0 is not allowed: at most 200 m/s (it looks like km/h: the unit is m/s, e.g. 83.33)"),
])
def test_bad_options_exit_2_one_line(tmp_path, args, message):
    out = tmp_path / "never"
    result = runner.invoke(app, ["wheelset", "simulate", "configs/wheelset_textbook.toml", *args, "--out", str(out)])
    assert result.exit_code == 2
    assert message in result.output
    assert len(result.output.strip().splitlines()) == 1
    assert not out.exists()


def test_bad_config_key_exit_2(tmp_path):
    config = tmp_path / "bad.toml"
    config.write_text('[model]\nname = "wheelset"\n[creep]\nlaw = "coulomb"\n')
    result = runner.invoke(app, ["wheelset", "simulate", str(config), "--out", str(tmp_path / "o")])
    assert result.exit_code == 2
    assert "creep.law" in result.output and "coulomb" in result.output
    assert "Traceback" not in result.output
    assert not (tmp_path / "o").exists()


def test_help_shows_units():
    result = runner.invoke(app, ["wheelset", "simulate", "--help"])
    assert result.exit_code == 0
    text = "".join(ch for ch in result.output if not ch.isspace() and ch not in "│")  # undo rich's wrapping
    for unit in ("V(m/s;", "time(s;", "samples(s;", "wheelset(m;"):  # --speed, --duration, --output-step, --initial-lateral
        assert unit in text


def test_out_that_is_a_file_exits_2_before_simulating(tmp_path):
    in_the_way = tmp_path / "afile"
    in_the_way.write_text("keep me")
    result = runner.invoke(app, ["wheelset", "simulate", "configs/wheelset_textbook.toml", "--speed", "30",
                                 "--duration", "0.1", "--out", str(in_the_way)])
    assert result.exit_code == 2, result.output
    assert "is a file, not a directory" in result.output and "Traceback" not in result.output
    assert len(result.output.strip().splitlines()) == 1
    assert in_the_way.read_text() == "keep me"


@pytest.mark.parametrize("speed_args, named", [(["--speed", "60"], "--speed"), ([], "simulation.speed")])
def test_a_curve_run_at_a_speed_in_kmh_exits_2_naming_it(tmp_path, speed_args, named):
    # R 1000 m, 100 mm cant at 60 m/s (60 km/h meant): 3.6 - 0.654 = 2.95 m/s^2 unbalanced
    import tomllib

    from railwear.io.config import toml_text

    data = tomllib.loads(open("configs/wheelset_textbook.toml").read())
    data.setdefault("track", {}).update(kind="curve", radius=1000.0, cant=0.1)
    if not speed_args:
        data.setdefault("simulation", {})["speed"] = 60.0
    config = tmp_path / "curve.toml"
    config.write_text(toml_text(data))
    out = tmp_path / "never"
    result = runner.invoke(app, ["wheelset", "simulate", str(config), *speed_args, "--out", str(out)])
    assert result.exit_code == 2, result.output
    assert f"[track] and {named}" in result.output and "2.95 m/s^2" in result.output
    assert "it looks like km/h: the unit is m/s, e.g. 16.67" in result.output
    assert len(result.output.strip().splitlines()) == 1 and not out.exists()
