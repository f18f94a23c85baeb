"""Bifurcation sweep on the plain-numpy reference wheelset (saturating creep, flange spring).

Facts checked: below the linear critical speed V_c (the textbook matrix's eigenvalues, computed
in tests/textbook_reference.py, not by the package) the small disturbance
decays; above it the small disturbance grows into hunting; the limit cycle from the large
disturbance exists from some V_nl <= V_c on (a flange makes the bifurcation subcritical
or at least not later than V_c); amplitudes are bounded by the flange (gap + a fraction).
The Dask run gives the same numbers as the serial one (each speed a pure task).
"""

from __future__ import annotations

import numpy as np
import pytest

from railwear.analysis.bifurcation import BifurcationError, BifurcationSettings, measure, run_bifurcation
from railwear.analysis.stability import ReferenceWheelset, TextbookCoefficients

from textbook_reference import coefficients_of, critical_speed

C = TextbookCoefficients(m=1250.0, I_z=700.0, b=0.75, r0=0.45, conicity=0.2, k_y=1e6, k_psi=1e6, f11=1e7, f22=1e7)
MODEL = ReferenceWheelset(C, saturation=0.3 * 60e3, flange_stiffness=1e8, flange_gap=7e-3)
SETTINGS = BifurcationSettings(duration=4.0)


def test_measure_of_a_known_signal():
    t = np.linspace(0, 4, 4001)
    result = measure(t, 3e-3 * np.sin(2 * np.pi * 5 * t), SETTINGS)
    assert result["amplitude"] == pytest.approx(3e-3, rel=1e-4)  # sampled sine: 1e-4 from the sampling
    assert result["ratio"] == pytest.approx(1.0, rel=1e-3)
    decaying = measure(t, 3e-3 * np.exp(-t) * np.sin(2 * np.pi * 5 * t), SETTINGS)
    assert decaying["ratio"] < 0.5


def test_serial_sweep_brackets_the_linear_critical_speed():
    vc, _ = critical_speed(**coefficients_of(C))  # numpy on the textbook equations, written in the test
    speeds = np.array([0.8 * vc, 0.95 * vc, 1.1 * vc, 1.3 * vc])
    result = run_bifurcation(MODEL, speeds, SETTINGS)
    assert result.state_small[0] == "decayed" and result.state_small[1] in ("decayed", "decaying")
    assert result.state_small[2] in ("sustained", "growing") and result.state_small[3] == "sustained"
    assert result.nonlinear_critical_speed is not None and result.nonlinear_critical_speed <= speeds[2]
    assert np.all(result.amplitude_large[2:] < 7e-3 + 1e-3) and np.all(result.amplitude_large[2:] > 5e-3)
    assert result.summary()["nonlinear_critical_speed_m_s"] == result.nonlinear_critical_speed


def test_dask_sweep_equals_serial():
    speeds = np.array([35.0, 50.0])
    from railwear.analysis.commands import run_on_dask

    serial = run_bifurcation(MODEL, speeds, SETTINGS)
    dask = run_on_dask(MODEL, speeds, SETTINGS, workers=1)
    assert np.array_equal(serial.amplitude_large, dask.amplitude_large)
    assert np.array_equal(serial.amplitude_small, dask.amplitude_small)
    assert dask.workers == 1


@pytest.mark.parametrize("key, value", [("duration", -1.0), ("tail", 0.8), ("threshold", 0.0), ("output_step", 10.0)])
def test_bad_settings(key, value):
    with pytest.raises(BifurcationError, match=key):
        BifurcationSettings(**{key: value})


def test_command_on_the_textbook_wheelset(tmp_path):
    """The linear textbook wheelset (V_c = 102.8 m/s) has no limit cycle: below V_c both starts
    decay, above it they grow (or leave the table); the summary holds the linear V_c. A run off
    the tables measured no motion of the model: the files are written, exit 4 and one line."""
    import csv
    import json
    from pathlib import Path

    from typer.testing import CliRunner

    from railwear.cli import app

    config = Path(__file__).resolve().parents[3] / "configs" / "wheelset_textbook.toml"
    result = CliRunner().invoke(app, ["wheelset", "bifurcation", str(config), "--speeds", "80,120", "--duration", "1",
                                      "--large-disturbance", "0.002", "--workers", "0", "--out", str(tmp_path),
                                      "--no-progress"])
    rows = list(csv.DictReader((tmp_path / "bifurcation.csv").open()))
    assert rows[0]["state_large_disturbance"] in ("decayed", "decaying")
    assert rows[1]["state_small_disturbance"] in ("growing", "stopped", "off_table")
    assert rows[1]["state_large_disturbance"] in ("growing", "stopped", "off_table")
    summary = json.loads((tmp_path / "summary.json").read_text())
    invalid = [s for r in rows for s in (r["state_large_disturbance"], r["state_small_disturbance"])
               if s in ("stopped", "off_table")]
    assert result.exit_code == (4 if invalid else 0), result.output
    assert summary["valid"] is not bool(invalid) and len(summary["invalid_runs"]) == len(invalid)
    assert summary["nonlinear_critical_speed_m_s"] is None
    assert summary["linear_critical_speed_m_s"] == pytest.approx(102.8227, rel=1e-5)
    assert (tmp_path / "bifurcation.png").is_file()


def test_sweep_on_an_existing_scheduler_equals_serial():
    """--scheduler ADDR: the sweep runs on a cluster someone else started (here a 1-worker LocalCluster)."""
    from distributed import Client

    from railwear.distributed.sweep import local_cluster

    from railwear.analysis.commands import run_on_dask

    speeds = np.array([50.0])
    serial = run_bifurcation(MODEL, speeds, SETTINGS)
    with local_cluster(1) as cluster, Client(cluster):
        remote = run_on_dask(MODEL, speeds, SETTINGS, scheduler=cluster.scheduler_address)
    assert np.array_equal(serial.amplitude_large, remote.amplitude_large)
    assert remote.workers == 1
