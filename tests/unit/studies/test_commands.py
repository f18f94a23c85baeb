"""``railwear study ...`` commands: outputs and clear errors."""

import csv

from typer.testing import CliRunner

from railwear.cli import app

runner = CliRunner()


def test_study_group_lists_every_study():
    result = runner.invoke(app, ["study", "--help"])
    assert result.exit_code == 0
    for name in ("fourier", "collection-window", "random-ground", "growth-spectrum", "polygonisation-map",
                 "high-speed", "curvature-flow"):
        assert name in result.output


def test_growth_spectrum_writes_the_csv(tmp_path):
    out = tmp_path / "spectrum"
    result = runner.invoke(app, ["study", "growth-spectrum", "--moment", "-225", "--orders", "8:9", "--nodes", "256",
                                 "--warmup", "10", "--window", "5", "--out", str(out)])
    assert result.exit_code == 0, result.output
    with (out / "spectrum.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    assert list(rows[0]) == ["order", "growth_rate", "migration_rate"]
    assert [int(r["order"]) for r in rows] == [8, 9]
    # Order 8 grows, order 9 decays (see test_growth_spectrum); the order-8 crest moves against rolling.
    assert float(rows[0]["growth_rate"]) > 0 > float(rows[1]["growth_rate"])
    assert float(rows[0]["migration_rate"]) < 0
    assert (out / "spectrum.png").stat().st_size > 10_000


def test_bad_arguments_exit_2_and_name_the_value(tmp_path):
    cases = [
        (["study", "growth-spectrum", "--orders", "3:x"], "3:x"),
        (["study", "growth-spectrum", "--moment", "100"], "100"),
        (["study", "growth-spectrum", "--amplitude", "0.01"], "0.01"),
        (["study", "polygonisation-map", "--moments", "-100,abc"], "abc"),
        (["study", "polygonisation-map", "--moments", "-100,50"], "50"),
    ]
    for arguments, named in cases:
        result = runner.invoke(app, arguments + ["--out", str(tmp_path / "x")])
        assert result.exit_code == 2, arguments
        assert named in result.output, (arguments, result.output)
