"""Linear stability: the textbook matrix, its critical speed, and the scan machinery on a model.

The textbook matrix is checked against a second independent route, the characteristic
polynomial det(s^2 M + s C / V + K) = 0 solved for a purely imaginary root s = i omega
(real and imaginary parts zero: two equations in omega^2 and V). The model scan is checked
on :class:`ReferenceWheelset` (per-wheel creep forces in plain numpy, with a cyclic state).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from railwear.analysis.stability import (ReferenceWheelset, StabilityError, TextbookCoefficients, dominant_eigenvalue,
                                         model_matrix, model_scan, parse_range, textbook_critical_speed,
                                         textbook_matrix)

from textbook_reference import coefficients_of
from textbook_reference import critical_speed as reference_critical_speed

BASE = TextbookCoefficients(m=1250.0, I_z=700.0, b=0.75, r0=0.45, conicity=0.2, k_y=1e6, k_psi=1e6, f11=1e7, f22=1e7)


def polynomial_critical_speed(c: TextbookCoefficients) -> tuple[float, float]:
    """V_c and f from (m s^2 + a s + k_y)(I s^2 + d s + k_psi) + q = 0 at s = i w (a = 2 f22/V, d = 2 f11 b^2/V)."""
    q = 4.0 * c.f11 * c.f22 * c.b * c.conicity / c.r0

    def residual(V):
        a, d = 2 * c.f22 / V, 2 * c.f11 * c.b ** 2 / V
        # imaginary part: a w (k_psi - I w^2) + d w (k_y - m w^2) = 0 -> w^2
        w2 = (a * c.k_psi + d * c.k_y) / (a * c.I_z + d * c.m)
        return (c.k_y - c.m * w2) * (c.k_psi - c.I_z * w2) - a * d * w2 + q, w2

    V = brentq(lambda v: residual(v)[0], 1.0, 1000.0, xtol=1e-12, rtol=1e-14)
    return V, math.sqrt(residual(V)[1]) / (2 * math.pi)


@pytest.mark.parametrize("k_psi, conicity", [(1e6, 0.2), (2e6, 0.1), (1e7, 0.2), (5e6, 0.4)])
def test_textbook_matrix_against_the_characteristic_polynomial(k_psi, conicity):
    c = BASE.replace(k_psi=k_psi, conicity=conicity)
    v_matrix, f_matrix = textbook_critical_speed(c)
    v_poly, f_poly = polynomial_critical_speed(c)
    # two independent routes to the same root: agreement to the bisection tolerance (1e-10)
    assert v_matrix == pytest.approx(v_poly, rel=1e-8)
    assert f_matrix == pytest.approx(f_poly, rel=1e-6)
    assert 30.0 < v_matrix < 150.0


def test_textbook_low_speed_stable_high_speed_unstable():
    # V_c from the test's own numpy solution of the equations (tests/textbook_reference.py)
    vc, _ = reference_critical_speed(**coefficients_of(BASE))
    assert textbook_critical_speed(BASE)[0] == pytest.approx(vc, rel=1e-8)
    assert dominant_eigenvalue(np.linalg.eigvals(textbook_matrix(BASE, 0.9 * vc))).real < 0
    assert dominant_eigenvalue(np.linalg.eigvals(textbook_matrix(BASE, 1.1 * vc))).real > 0


def test_model_linearisation_equals_textbook_matrix():
    """Central differences of a linear rhs are exact: the model's 4x4 block is the textbook matrix."""
    model = ReferenceWheelset(BASE, speed=37.0)
    a = model_matrix(model)
    order = [0, 2, 1, 3]  # model state (y, y', psi, psi') -> textbook (y, psi, y', psi')
    block = a[np.ix_(order, order)]
    reference = textbook_matrix(BASE, 37.0)
    assert np.allclose(block, reference, rtol=1e-7, atol=1e-6 * np.abs(reference).max())
    assert np.allclose(a[:, 4], 0.0)  # the cyclic distance state


def test_harmonic_linearisation_of_a_linear_rhs_is_exact_and_of_a_cubic_known():
    from railwear.analysis.stability import jacobian

    model = ReferenceWheelset(BASE, speed=37.0)
    steps = np.full(5, 1e-3)
    assert np.allclose(jacobian(model.rhs, np.zeros(5), steps, "harmonic"), model_matrix(model), rtol=1e-9, atol=1e-6)
    # f(x) = x^3: describing function 3 a^2 / 4 (the sin^4 mean), secant a^2
    cubic = lambda t, x: x ** 3  # noqa: E731
    a = 0.2
    assert jacobian(cubic, np.zeros(1), np.array([a]), "harmonic")[0, 0] == pytest.approx(0.75 * a * a, rel=1e-12)
    assert jacobian(cubic, np.zeros(1), np.array([a]), "secant")[0, 0] == pytest.approx(a * a, rel=1e-12)


def test_model_scan_ignores_the_cyclic_state_and_matches_the_reference():
    vc_ref, f_ref = reference_critical_speed(**coefficients_of(BASE))  # independent of the package
    result = model_scan(ReferenceWheelset(BASE), np.arange(5.0, 150.0, 1.0))
    assert result.critical_speed == pytest.approx(vc_ref, rel=1e-5)  # bisection tolerance 1e-6
    assert result.hunting_frequency == pytest.approx(f_ref, rel=1e-4)
    assert np.all(result.max_real_part[result.speeds < vc_ref] < 0)
    assert np.all(result.max_real_part[result.speeds > vc_ref] > 0)
    assert result.summary()["linear_critical_speed_m_s"] == result.critical_speed


def test_stable_over_the_range_gives_none():
    result = model_scan(ReferenceWheelset(BASE), np.arange(5.0, 30.0, 1.0))
    assert result.critical_speed is None and result.hunting_frequency is None
    assert result.summary()["hunting_frequency_hz"] is None


@pytest.mark.parametrize("text, expected", [("5:150:1", 146), ("1:2:0.5", 3), ("10,20,30", 3), ("5:5:1", 1)])
def test_parse_range(text, expected):
    assert parse_range(text).size == expected


@pytest.mark.parametrize("text", ["5:150", "a:b:c", "150:5:1", "5:150:0", "0:10:1", "-1,2", "", "3,2", "1:nan:1"])
def test_parse_range_rejects(text):
    with pytest.raises(StabilityError, match="--speeds"):
        parse_range(text)


# ---------------------------------------------------------------------------------------
# The command's outputs (on the reference wheelset) and its user errors


def test_write_stability_outputs(tmp_path):
    import csv
    import json

    from railwear.analysis.commands import write_stability
    from railwear.wheelset.analysis_adapter import WHEELSET

    write_stability(WHEELSET, ReferenceWheelset(BASE), np.arange(5.0, 100.0, 5.0), tmp_path, 1e-5)
    with (tmp_path / "stability.csv").open() as handle:
        rows = list(csv.reader(handle))
    assert rows[0] == ["speed_m_s", "max_real_part_1_s", "frequency_hz"] and len(rows) == 20
    summary = json.loads((tmp_path / "summary.json").read_text())
    vc, _ = reference_critical_speed(**coefficients_of(BASE))  # independent of the package
    assert summary["linear_critical_speed_m_s"] == pytest.approx(vc, rel=1e-5)
    # the reference wheelset exposes textbook coefficients, so the command adds the independent scan
    assert summary["textbook_critical_speed_m_s"] == pytest.approx(vc, rel=1e-8)
    assert abs(summary["relative_difference_to_textbook"]) < 1e-5
    assert (tmp_path / "root_locus.png").stat().st_size > 10_000


@pytest.mark.parametrize("args, message", [
    (["stability", "missing.toml"], "no such file"),
    (["stability", "CONFIG", "--speeds", "5:1:1"], "--speeds"),
    (["stability", "CONFIG", "--amplitude", "-1"], "--amplitude"),
    (["bifurcation", "CONFIG", "--speeds", "x"], "--speeds"),
    (["bifurcation", "CONFIG", "--speeds", "5:10:1", "--workers", "-1"], "--workers"),
    (["bifurcation", "CONFIG", "--speeds", "5:10:1", "--duration", "0"], "duration"),
    (["curving", "CONFIG", "--radius", "10:20:5"], "--radius"),
    (["curving", "CONFIG", "--cant", "0.5"], "--cant"),
    (["curving", "CONFIG", "--speed", "-3"], "--speed"),
    (["curving", "CONFIG", "--radius", "0.3:5:0.1"], "(it looks like km: the unit is m, e.g. 300)"),
    (["curving", "CONFIG", "--cant", "150"], "(it looks like mm: the unit is m, e.g. 0.15)"),
    (["stability", "CONFIG", "--set", "mass=3"], "--set"),
    (["stability", "CONFIG", "--linearisation", "cubic"], "--linearisation"),
])
def test_user_errors_exit_2_and_write_nothing(tmp_path, args, message):
    from typer.testing import CliRunner

    from railwear.cli import app

    config = tmp_path / "c.toml"
    config.write_text("")
    args = [str(config) if a == "CONFIG" else a for a in args]
    out = tmp_path / "out"
    result = CliRunner().invoke(app, ["wheelset", *args, "--out", str(out)])
    assert result.exit_code == 2, result.output
    text = result.stderr if hasattr(result, "stderr") else result.output
    assert message in text and len(text.strip().splitlines()) == 1 and "Traceback" not in text
    assert not out.exists()


def test_bad_override_of_a_real_config_names_the_key(tmp_path):
    from pathlib import Path

    from typer.testing import CliRunner

    from railwear.cli import app

    config = Path(__file__).resolve().parents[3] / "configs" / "wheelset_textbook.toml"
    out = tmp_path / "out"
    result = CliRunner().invoke(app, ["wheelset", "stability", str(config), "--set", "wheelset.mass=-5",
                                      "--out", str(out)])
    assert result.exit_code == 2
    text = result.stderr if hasattr(result, "stderr") else result.output
    assert "mass" in text and len(text.strip().splitlines()) == 1 and not out.exists()


def test_the_wheelset_root_locus_marks_the_hunting_root_and_both_critical_speeds(tmp_path):
    """The figure of a scan with a textbook reference: the crossing root starred on (a), the
    model's and the textbook's critical speeds as vertical lines on (b), the view clipped to the
    roots shown (none beyond the axes)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from railwear.analysis.stability import StabilityResult
    from railwear.plots import wheelset as figures

    speeds = np.linspace(10.0, 60.0, 11)
    # one hunting pair crossing at 40 m/s (real part (V - 40)/10), one heavily damped real root
    eig = [np.array([(v - 40.0) / 10 + 1j * 2 * np.pi * 5, (v - 40.0) / 10 - 1j * 2 * np.pi * 5, -1.0e4])
           for v in speeds]
    def scan(eigs, critical):
        top = np.array([e[np.argmax(e.real)] for e in eigs])
        return StabilityResult(speeds, top.real, np.abs(top.imag) / (2 * np.pi), eigs, critical, 5.0)

    result = scan(eig, 40.0)
    reference = scan([e - 0.05 for e in eig], 40.5)
    shown = {}
    close = plt.close

    def keep(fig):
        shown["fig"] = fig

    plt.close = keep
    try:
        figures.plot_root_locus(result, tmp_path / "rl.png", reference=reference)
    finally:
        plt.close = close
    ax, bx = shown["fig"].axes[:2]  # the colour bar and the twin axis come after
    star = [line for line in ax.get_lines() if line.get_marker() == "*"]
    assert len(star) == 1 and star[0].get_xdata()[0] == pytest.approx(0.0, abs=1e-12)
    assert ax.get_xlim()[0] > -1.0e3  # the -1e4 root is clipped, not squeezing the view
    vlines = sorted(line.get_xdata()[0] for line in bx.get_lines() if line.get_linestyle() in (":", "--")
                    and len(set(line.get_xdata())) == 1)
    assert vlines == pytest.approx([40.0, 40.5])  # model 40, textbook (shifted by 0.05 * 10) 40.5
    close(shown["fig"])
