"""`railwear vehicle stability | simulate | bifurcation | curving` on the textbook vehicle.

Outputs have their documented columns and keys; the linear critical speed agrees with an
independent eigenvalue computation (the textbook matrix of tests/validation, written from the
equations without railwear code); every user mistake is exit 2, one line, nothing written;
an invalid result (a run off the tables, a radius off the tables) is exit 4, one line, results kept.
"""

from __future__ import annotations

import csv
import importlib.util
import json
import math
import re
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from typer.testing import CliRunner

from railwear.cli import app

ROOT = Path(__file__).resolve().parents[3]
TEXTBOOK = str(ROOT / "configs" / "vehicle_textbook.toml")
WHEELSET_CONFIG = str(ROOT / "configs" / "wheelset_textbook.toml")
runner = CliRunner()


def _invoke(*args):
    return runner.invoke(app, ["vehicle", *args])


def _one_line(result) -> str:
    """The one line on stderr (an invalid result still lists the files it kept on stdout)."""
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.output
    assert "Traceback" not in result.output
    if result.exit_code == 2:
        assert not result.stdout.strip(), result.output  # a mistake: nothing else said
    return lines[0]


def _csv(path: Path) -> list[dict]:
    with path.open() as handle:
        return list(csv.DictReader(handle))


def _reference():
    """tests/validation/test_vehicle_textbook.py as a module (its textbook matrix and values)."""
    spec = importlib.util.spec_from_file_location("vehicle_textbook_reference",
                                                  ROOT / "tests" / "validation" / "test_vehicle_textbook.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


# ---------------------------------------------------------------------------------------
# stability


def test_stability_critical_speed_agrees_with_the_textbook_matrix(tmp_path):
    out = tmp_path / "st"
    result = _invoke("stability", TEXTBOOK, "--speeds", "5:100:1", "--out", str(out), "--no-progress")
    assert result.exit_code == 0, result.output
    summary = json.loads((out / "summary.json").read_text())
    for key in ("linear_critical_speed_m_s", "hunting_frequency_hz", "critical_mode_body", "critical_mode_amplitudes",
                "critical_mode_scales", "config_toml", "overrides"):
        assert key in summary, key
    rows = _csv(out / "stability.csv")
    assert list(rows[0]) == ["speed_m_s", "max_real_part_1_s", "frequency_hz"]
    assert len(rows) == 96
    assert (out / "root_locus.png").stat().st_size > 10_000

    ref = _reference()
    from railwear.vehicle.model import load_vehicle_config

    values = ref._values(load_vehicle_config(TEXTBOOK))

    def max_real(speed):
        return float(np.linalg.eigvals(ref.textbook_matrix(values, 1, speed)).real.max())

    expected = ref.critical_speed(max_real, low=5.0, high=100.0, tol=1e-8)
    # the tolerance; the kernel is linear here, so both agree to ~1e-6 in fact
    assert summary["linear_critical_speed_m_s"] == pytest.approx(expected, rel=5e-3)
    # hunting frequency: |Im| / 2 pi of the textbook's crossing root
    ev = np.linalg.eigvals(ref.textbook_matrix(values, 1, expected))
    crossing = ev[np.argmax(ev.real)]
    assert summary["hunting_frequency_hz"] == pytest.approx(abs(crossing.imag) / (2 * math.pi), rel=5e-3)
    # the critical mode: the body moving most has relative amplitude 1, the others below
    amplitudes = summary["critical_mode_amplitudes"]
    assert set(amplitudes) == {"wheelset1", "wheelset2", "bogie1"}
    assert amplitudes[summary["critical_mode_body"]] == pytest.approx(1.0)
    assert all(0 <= a <= 1 for a in amplitudes.values())


def test_critical_mode_body_from_the_textbook_eigenvector():
    """The body of the critical mode from the textbook matrix's own eigenvector (independent)."""
    from railwear.vehicle.analysis import critical_mode
    from railwear.vehicle.model import VehicleModel, load_vehicle_config

    config = load_vehicle_config(TEXTBOOK)
    ref = _reference()
    values = ref._values(config)
    vc = ref.critical_speed(lambda s: float(np.linalg.eigvals(ref.textbook_matrix(values, 1, s)).real.max()),
                            low=5.0, high=100.0, tol=1e-8)
    ev, vectors = np.linalg.eig(ref.textbook_matrix(values, 1, vc))
    v = np.abs(vectors[:, int(np.argmax(ev.real))])
    b, a = values["bb"], values["a"]
    amplitude = {"wheelset1": math.hypot(v[0], b * v[1]), "wheelset2": math.hypot(v[2], b * v[3]),
                 "bogie1": math.hypot(v[4], a * v[5])}
    largest = max(amplitude.values())
    mode = critical_mode(VehicleModel(config), vc, 1e-5)
    assert mode["critical_mode_body"] == max(amplitude, key=amplitude.get)
    for body, value in amplitude.items():
        assert mode["critical_mode_amplitudes"][body] == pytest.approx(value / largest, rel=1e-3, abs=1e-4)


def test_stability_summary_holds_the_config_as_run(tmp_path):
    out = tmp_path / "st"
    result = _invoke("stability", TEXTBOOK, "--speeds", "20:80:2", "--set", "primary.yaw_stiffness=2e7",
                     "--out", str(out), "--no-progress")
    assert result.exit_code == 0, result.output
    summary = json.loads((out / "summary.json").read_text())
    assert summary["overrides"] == ["primary.yaw_stiffness=2e7"]
    assert "yaw_stiffness = 20000000.0" in summary["config_toml"]
    import tomllib

    assert tomllib.loads(summary["config_toml"])["primary"]["yaw_stiffness"] == 2e7


# ---------------------------------------------------------------------------------------
# simulate


def test_simulate_writes_the_dataset_and_figures(tmp_path):
    out = tmp_path / "sim"
    result = _invoke("simulate", TEXTBOOK, "--speed", "30", "--duration", "0.5", "--initial-lateral", "0.002",
                     "--out", str(out))
    assert result.exit_code == 0, result.output
    with xr.open_dataset(out / "results.nc") as ds:
        assert ds["lateral_displacement"].dims == ("time", "wheelset")
        assert ds["yaw_angle"].dims == ("time", "wheelset")
        assert list(ds["wheelset"].values) == [1, 2]
        # --initial-lateral shifts every wheelset, not the frame
        assert np.allclose(ds["lateral_displacement"].values[0], 0.002)
        assert ds["bogie1_y"].values[0] == 0.0
        assert ds["time"].values[-1] == pytest.approx(0.5)
        assert ds["lateral_displacement"].attrs["units"] == "m"
        assert ds["wheelset1_right_1_normal_force"].attrs["units"] == "N"
        assert ds.attrs["outcome"] == "completed"
        assert json.loads(ds.attrs["overrides"]) == []
    for figure in ("time_series.png", "leading_wheelset_forces.png"):
        assert (out / "figures" / figure).stat().st_size > 10_000
    assert not list(out.glob(".*partial*"))


def test_simulate_off_the_tables_exits_4_naming_the_event(tmp_path):
    out = tmp_path / "sim"
    # 60 m/s is beyond the linear critical speed (46.2 m/s): the conical vehicle hunts off the 12-mm tables
    result = _invoke("simulate", TEXTBOOK, "--speed", "60", "--duration", "3", "--no-figures", "--out", str(out))
    assert result.exit_code == 4, result.output
    line = _one_line(result)
    assert "off_table" in line and "results kept" in line
    with xr.open_dataset(out / "results.nc") as ds:
        assert ds.attrs["event_name"] == "off_table"
        assert ds["time"].values[-1] < 3.0


# ---------------------------------------------------------------------------------------
# bifurcation


def test_bifurcation_serial_outputs(tmp_path):
    out = tmp_path / "bif"
    result = _invoke("bifurcation", TEXTBOOK, "--speeds", "30,40", "--duration", "2", "--workers", "0",
                     "--out", str(out), "--no-progress")
    assert result.exit_code == 0, result.output
    rows = _csv(out / "bifurcation.csv")
    assert list(rows[0])[:5] == ["speed_m_s", "amplitude_large_disturbance_m", "amplitude_small_disturbance_m",
                                 "state_large_disturbance", "state_small_disturbance"]
    assert [float(r["speed_m_s"]) for r in rows] == [30.0, 40.0]
    # every wheelset starts shifted: the leading one's largest |y| is the disturbance (the motion decays)
    assert float(rows[0]["max_abs_lateral_large_m"]) == pytest.approx(8e-3)
    assert all(r["state_large_disturbance"] in ("decayed", "decaying") for r in rows)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["nonlinear_critical_speed_m_s"] is None  # linear, stable below 46.2 m/s: no cycle
    assert summary["linear_critical_speed_m_s"] is None  # none within 30..40 m/s
    assert summary["invalid_runs"] == [] and "config_toml" in summary
    assert (out / "bifurcation.png").stat().st_size > 10_000


def test_bifurcation_off_the_tables_exits_4(tmp_path):
    out = tmp_path / "bif"
    result = _invoke("bifurcation", TEXTBOOK, "--speeds", "60", "--duration", "3", "--workers", "0",
                     "--out", str(out), "--no-progress")
    assert result.exit_code == 4, result.output
    line = _one_line(result)
    assert "60 m/s" in line and "off_table" in line
    rows = _csv(out / "bifurcation.csv")
    assert rows[0]["state_large_disturbance"] == "off_table"
    assert json.loads((out / "summary.json").read_text())["invalid_runs"]


# ---------------------------------------------------------------------------------------
# curving


def test_curving_rows_per_radius_and_wheelset(tmp_path):
    from railwear.vehicle.curving import WHEELSET_COLUMNS

    out = tmp_path / "cur"
    result = _invoke("curving", TEXTBOOK, "--radius", "1000,2000,5000", "--speed", "20", "--out", str(out),
                     "--no-progress")
    assert result.exit_code == 0, result.output
    rows = _csv(out / "curving.csv")
    assert tuple(rows[0]) == WHEELSET_COLUMNS
    assert [(float(r["radius_m"]), int(r["wheelset"])) for r in rows] == [
        (1000.0, 1), (1000.0, 2), (2000.0, 1), (2000.0, 2), (5000.0, 1), (5000.0, 2)]
    assert all(r["converged"] == "1" and r["off_table"] == "0" for r in rows)
    # the leading wheelset of a bogie runs with positive angle of attack (flange towards the outer rail)
    assert all(float(r["yaw_angle_rad"]) > 0 for r in rows if r["wheelset"] == "1")
    summary = json.loads((out / "summary.json").read_text())
    assert summary["all_converged"] is True and len(summary["checks"]) == 3
    assert {"lateral_force_balance", "roll_balance", "load_transfer_N", "load_transfer_estimate_N"} <= set(summary["checks"][0])
    # the textbook vehicle balances its lateral forces like any vehicle (docs/vehicle.md, curving checks)
    assert all(abs(c["lateral_force_balance"] - 1.0) < 5e-3 for c in summary["checks"])
    assert (out / "curving.png").stat().st_size > 10_000


def test_curving_off_the_tables_exits_4_naming_the_radius(tmp_path):
    out = tmp_path / "cur"
    # conical wheels have no flange: in R 300 at 20 m/s the leading wheelset runs past the 12-mm tables
    result = _invoke("curving", TEXTBOOK, "--radius", "300,5000", "--speed", "20", "--out", str(out),
                     "--no-progress")
    assert result.exit_code == 4, result.output
    line = _one_line(result)
    assert "1 of 2 radii" in line and "R = 300 m: off the contact tables" in line and "not valid" in line
    assert "5000" not in line.split("results in")[0]
    assert (out / "curving.csv").exists() and (out / "summary.json").exists()


# ---------------------------------------------------------------------------------------
# mistakes: exit 2, one line, nothing written


MISTAKES = [
    (["stability", TEXTBOOK, "--speeds", "100:300:10"], "it looks like km/h"),
    (["simulate", TEXTBOOK, "--speed", "160"], "it looks like km/h"),
    (["bifurcation", TEXTBOOK, "--speeds", "160", "--workers", "0"], "it looks like km/h"),
    (["curving", TEXTBOOK, "--radius", "1000", "--speed", "160"], "it looks like km/h"),
    (["curving", TEXTBOOK, "--radius", "0.3", "--speed", "20"], "it looks like km"),
    (["curving", TEXTBOOK, "--radius", "1000", "--speed", "20", "--cant", "150"], "it looks like mm"),
    (["curving", TEXTBOOK, "--radius", "150", "--speed", "40"], "unbalanced lateral acceleration"),
    (["simulate", TEXTBOOK, "--initial-lateral", "3"], "it looks like mm"),
    (["stability", TEXTBOOK, "--set", "primary.lateral_stiffnes=1"], "lateral_stiffnes"),
    (["simulate", TEXTBOOK, "--set", "primary.lateral_stiffness=\"2e6\""], "primary.lateral_stiffness"),
    (["stability", WHEELSET_CONFIG], "model.name = 'wheelset'"),
    (["simulate", WHEELSET_CONFIG], "model.name = 'wheelset'"),
    (["bifurcation", WHEELSET_CONFIG, "--speeds", "30"], "model.name = 'wheelset'"),
    (["curving", WHEELSET_CONFIG, "--radius", "1000"], "model.name = 'wheelset'"),
    (["stability", "no/such.toml"], "no such file"),
    (["stability", str(ROOT / "configs" / "tread_impulses.toml")], "model.name is not set (a disk config)"),
]


@pytest.mark.parametrize("args, message", MISTAKES, ids=lambda a: " ".join(a) if isinstance(a, list) else None)
def test_mistakes_exit_2_one_line_nothing_written(tmp_path, args, message):
    out = tmp_path / "never"
    result = _invoke(*args, "--out", str(out))
    assert result.exit_code == 2, result.output
    line = _one_line(result)
    assert line.startswith(f"railwear vehicle {args[0]}: ")
    assert message in line, line
    assert not out.exists()


@pytest.mark.parametrize("args", [["stability", TEXTBOOK], ["simulate", TEXTBOOK],
                                  ["bifurcation", TEXTBOOK, "--speeds", "30", "--workers", "0"],
                                  ["curving", TEXTBOOK, "--radius", "1000", "--speed", "20"]], ids=lambda a: a[0])
def test_a_file_as_out_exits_2_and_is_kept(tmp_path, args):
    in_the_way = tmp_path / "afile"
    in_the_way.write_text("keep me")
    result = _invoke(*args, "--out", str(in_the_way))
    assert result.exit_code == 2, result.output
    assert "--out" in _one_line(result) and "not a directory" in result.output
    assert in_the_way.read_text() == "keep me"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile"]


# ---------------------------------------------------------------------------------------
# help


UNIT = re.compile(r"\((?:[^()]*?[;,] )?(m|s|N m|m/s|W|N|rad|count|1)(?:[;,)][^()]*)?\)")


@pytest.mark.parametrize("name", ["stability", "simulate", "bifurcation", "curving"])
def test_every_quantity_option_shows_its_unit_and_no_markup_is_eaten(name):
    import typer

    group = typer.main.get_command(app)
    group.load("vehicle")
    command = group.commands["vehicle"].commands[name]
    for param in command.params:
        if param.param_type_name != "option" or param.is_flag or param.name in ("help", "overrides", "out",
                                                                                 "scheduler", "linearisation"):
            continue
        assert UNIT.search(param.help or ""), f"{name} {param.opts[0]}: no unit in {param.help!r}"
    for text in [command.help or ""] + [getattr(p, "help", None) or "" for p in command.params]:
        assert not re.search(r"(?<!\\)\[(?=[a-z#/@])", text), text
    shown = runner.invoke(app, ["vehicle", name, "--help"])
    assert shown.exit_code == 0
    assert "(m/s" in shown.output  # every command takes a speed or speeds in m/s
