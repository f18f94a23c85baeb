"""The reference partner (partners/disk_partner.py, no railwear import) drives a run.

The partner integrates the disk model with fixed-step RK4 (h = 2e-4 s) instead of
railwear's adaptive Dormand-Prince, so results agree to the accuracy of the two
collectors, not to round-off. Tolerances and why:
- P_bar and the radius change: 1 % of their range. The window monitor accepts a running
  mean once it changes by less than collection.tolerance = 1 % of the pattern's range, so
  P_bar is only defined to about that by either collector (measured: 0.13 %, dominated by
  the energy mapping inside railwear's longer steps: halving the partner's step moves
  its distance to railwear by less than 1e-5 of the range).
- mean power: 1e-5 relative (both integrate the same P(t); measured 1e-6).
- window: 1e-6 s and equal revolutions (windows end on whole revolutions; measured 4e-10 s).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from railwear.evolution.driver import Driver, build_simulation
from railwear.io.config import build_config
from railwear.io.results import ResultsStore

PARTNER = Path(__file__).resolve().parents[2] / "partners" / "disk_partner.py"
# Short windows keep the pure-Python partner at about 0.35 s per collection.
CASE = {
    "surface": {"nodes": 256},
    "collection": {"warmup": 0.5, "interval": 0.5, "min_window": 1.0},
    "outer": {"scheme": "heun", "step": 0.05, "final_time": 0.1},
}


def test_partner_imports_only_the_standard_library_numpy_and_scipy():
    import ast

    modules = set()
    for node in ast.walk(ast.parse(PARTNER.read_text())):
        if isinstance(node, ast.Import):
            modules.update(alias.name.split(".")[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module:
            modules.add(node.module.split(".")[0])
    assert "railwear" not in modules
    assert modules - set(sys.stdlib_module_names) == {"numpy", "scipy"}


def test_reference_partner_drives_a_run_to_the_same_result(tmp_path, start_process):
    config = build_config(CASE)
    reference = Driver(build_simulation(config)).run().rows
    (tmp_path / "case.toml").write_text(config.to_toml())
    exchange, out = tmp_path / "exchange", tmp_path / "run"
    partner = start_process([sys.executable, "-I", str(PARTNER), "--exchange", str(exchange), "--idle-timeout", "300"],
                        tmp_path / "partner.log")
    driver = start_process([sys.executable, "-m", "railwear.cli", "cosim", "driver", "--exchange", str(exchange),
                        str(tmp_path / "case.toml"), "--out", str(out), "--quiet", "--timeout", "120"],
                       tmp_path / "driver.log")
    assert driver.wait(timeout=300) == 0, (tmp_path / "driver.log").read_text()
    assert partner.wait(timeout=60) == 0, (tmp_path / "partner.log").read_text()
    rows = ResultsStore(out).load().rows
    assert len(rows) == len(reference)
    for index, (a, b) in enumerate(zip(reference, rows)):
        assert b["revolutions"] == a["revolutions"], index
        assert abs(b["window"] - a["window"]) < 1e-6, index
        np.testing.assert_allclose(b["mean_power"], a["mean_power"], rtol=1e-5)
        power_range = np.ptp(a["mean_power_density"])
        assert np.max(np.abs(b["mean_power_density"] - a["mean_power_density"])) < 0.01 * power_range, index
        change_range = np.ptp(a["radius_change"])
        assert np.max(np.abs(b["radius_change"] - a["radius_change"])) <= 0.01 * change_range, index
        assert b["converged"] == a["converged"] and b["lift_off"] == a["lift_off"]
    assert rows[-1]["slow_time"] == pytest.approx(0.1)
