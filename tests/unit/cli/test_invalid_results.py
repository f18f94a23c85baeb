"""A result that is not valid never exits 0 (issue 22, point 3): exit 4 with the files kept and
one line, or exit 2 with nothing written when nothing could be run."""

from __future__ import annotations

import json
from pathlib import Path

from railwear.cli import app

from .conftest import error_line

ROOT = Path(__file__).resolve().parents[3]
TEXTBOOK = ROOT / "configs" / "wheelset_textbook.toml"
S1002 = ROOT / "configs" / "wheelset_s1002_uic60.toml"
PROFILES = ROOT / "tests" / "data" / "profiles"


def test_simulate_that_fails_exits_4_with_the_samples_kept(runner, tmp_path):
    """At 1e-9 m/s the creep damping 2 f22 / V is ~1e16 1/s: the step size underflows. The run said
    "outcome failure" only in the attrs and exited 0."""
    out = tmp_path / "out"
    line = error_line(runner.invoke(app, ["wheelset", "simulate", str(TEXTBOOK), "--speed", "1e-9", "--out", str(out),
                                          "--no-figures"]), code=4)
    assert "integration failed" in line and "not a valid result" in line and str(out / "results.nc") in line
    assert (out / "results.nc").is_file() and not (out / "summary.json").exists()


def test_simulate_that_covers_no_time_is_refused_before_running(runner, tmp_path):
    """An output step longer than the duration gave one sample at t = 0: "0 s simulated, outcome completed"."""
    out = tmp_path / "out"
    line = error_line(runner.invoke(app, ["wheelset", "simulate", str(TEXTBOOK), "--output-step", "5",
                                          "--duration", "1", "--out", str(out)]))
    assert "--output-step = 5.0 s" in line and "--duration = 1.0 s" in line
    assert not out.exists()


def test_bifurcation_with_runs_too_short_to_classify_exits_4(runner, tmp_path):
    """0.02 s at the 4-ms sampling is 6 samples: no amplitude can be measured (was 'decaying', exit 0)."""
    out = tmp_path / "out"
    line = error_line(runner.invoke(app, ["wheelset", "bifurcation", str(TEXTBOOK), "--speeds", "80", "--duration",
                                          "0.02", "--workers", "0", "--out", str(out), "--no-progress"]), code=4)
    assert "too_short" in line and "raise --duration" in line and "not valid" in line
    summary = json.loads((out / "summary.json").read_text())
    assert summary["valid"] is False and {r["state"] for r in summary["invalid_runs"]} == {"too_short"}
    assert (out / "bifurcation.csv").is_file()


def test_bifurcation_with_runs_off_the_tables_exits_4(runner, tmp_path):
    """Above the textbook wheelset's linear critical speed (102.8 m/s) its linear motion grows past
    the 12-mm tables within 1 s."""
    out = tmp_path / "out"
    line = error_line(runner.invoke(app, ["wheelset", "bifurcation", str(TEXTBOOK), "--speeds", "120", "--duration",
                                          "1", "--workers", "0", "--out", str(out), "--no-progress"]), code=4)
    assert "off_table" in line and "beyond the contact tables" in line and "120 m/s" in line
    assert json.loads((out / "summary.json").read_text())["valid"] is False


def test_curving_off_the_tables_exits_4(runner, tmp_path):
    """At 72 m/s in a 300-m curve (17 m/s^2 uncompensated) the solution shifted 20 mm, beyond
    the 12-mm tables, and was reported converged with exit 0. Since the physically scaled inner
    tolerances (rtol 1e-6, atol 1e-4) the settling run at 72 m/s ends near the inner wheel's
    lift-off (6.26 mm) instead, where a steady state inside the tables exists (outer Y/Q 1.43);
    at 85 m/s (24 m/s^2) both radii are off the tables (30 and 15 mm) with either tolerance."""
    out = tmp_path / "out"
    line = error_line(runner.invoke(app, ["wheelset", "curving", str(S1002), "--radius", "300,500", "--speed", "85",
                                          "--out", str(out), "--no-progress"]), code=4)
    assert "R = 300 m" in line and "beyond the tables' +-12 mm" in line and "not valid" in line
    summary = json.loads((out / "summary.json").read_text())
    assert summary["valid"] is False and summary["table_limit_m"] == 0.012
    assert 300.0 in [r["radius_m"] for r in summary["invalid_radii"]]
    assert (out / "curving.csv").is_file()


def test_a_rail_file_already_canted_is_not_inclined_again(runner, tmp_path):
    """The Manchester benchmark's UIC60 says "already canted"; with the default 1:40 it was tilted twice."""
    config = tmp_path / "canted.toml"
    config.write_text(f'[model]\nname = "wheelset"\n[profiles]\nkind = "files"\n'
                      f'wheel_file = "{PROFILES / "MBench_S1002_v3.prw"}"\nrail_file = "{PROFILES / "MBench_UIC60_v3.prr"}"\n')
    out = tmp_path / "out"
    line = error_line(runner.invoke(app, ["wheelset", "stability", str(config), "--speeds", "10,20", "--out", str(out),
                                          "--no-progress"]))
    assert "MBench_UIC60_v3.prr" in line and "already canted" in line and "set inclination = 0" in line
    assert not out.exists()
    result = runner.invoke(app, ["wheelset", "stability", str(config), "--speeds", "10,20", "--set",
                                 "profiles.inclination=0", "--out", str(out), "--no-progress"])
    assert result.exit_code == 0, result.output


def test_an_upright_measured_rail_is_inclined_as_configured():
    from railwear.io.profile_formats import read_profile
    from railwear.profiles.checks import canted_evidence

    assert canted_evidence(read_profile(PROFILES / "site_b_hr.prr")) is None
    assert canted_evidence(read_profile(PROFILES / "avg_HR.BAN")) is None
    assert "already canted" in canted_evidence(read_profile(PROFILES / "MBench_UIC60_v3.prr"))


def test_summaries_record_the_config_as_run_and_the_overrides(runner, tmp_path):
    """Point 5: summary.json says what was run: the --set overrides as given and applied."""
    for command, extra in (("simulate", ["--duration", "0.05", "--no-figures"]),
                           ("stability", ["--speeds", "20,40", "--no-progress"])):
        out = tmp_path / command
        result = runner.invoke(app, ["wheelset", command, str(TEXTBOOK), "--set", "wheelset.mass=1300",
                                     "--set", "creep.friction=0.3", *extra, "--out", str(out)])
        assert result.exit_code == 0, result.output
        summary = json.loads((out / "summary.json").read_text())
        assert summary["overrides"] == ["wheelset.mass=1300", "creep.friction=0.3"]
        assert summary["config_file"] == str(TEXTBOOK)
        assert "mass = 1300.0" in summary["config"] and "friction = 0.3" in summary["config"]


def test_a_disk_run_summary_records_the_config_as_run_and_the_options(runner, tiny_config, tmp_path):
    out = tmp_path / "run"
    result = runner.invoke(app, ["run", str(tiny_config), "--final-time", "0.04", "--out", str(out), "--quiet"])
    assert result.exit_code == 0, result.output
    summary = json.loads((out / "summary.json").read_text())
    assert summary["overrides"] == ["outer.final_time=0.04"] and summary["config_file"] == str(tiny_config)
    assert "final_time = 0.04" in summary["config"] and "nodes = 64" in summary["config"]
    assert "config" not in result.output  # the console table stays the key figures
