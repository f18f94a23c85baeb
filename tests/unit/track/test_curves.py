"""Curve layout quantities and the curve-speed plausibility bound (railwear.track.curves)."""

from __future__ import annotations

import math

import pytest

from railwear.track.curves import (MAX_UNBALANCED_ACCELERATION, cant_deficiency, curve_speed_problem,
                                   unbalanced_acceleration)


def test_balancing_speed_has_no_cant_deficiency_and_no_unbalanced_acceleration():
    # balancing speed V0 = sqrt(g R h / s): R 1000 m, h 0.1 m, s 1.5 m -> 25.57 m/s
    v0 = math.sqrt(9.81 * 1000.0 * 0.1 / 1.5)
    assert cant_deficiency(v0, 1000.0, 0.1) == pytest.approx(0.0, abs=1e-15)
    assert unbalanced_acceleration(v0, 1000.0, 0.1) == pytest.approx(0.0, abs=1e-15)


def test_unbalanced_acceleration_is_g_times_cant_deficiency_over_rail_spacing():
    # two forms of the same quasi-static balance: V^2/R - g h/s = g h_d / s (tolerance: round-off)
    for v, r, h in ((36.0, 1000.0, 0.1), (19.0, 300.0, 0.12), (60.0, 1000.0, 0.1)):
        assert unbalanced_acceleration(v, r, h) == pytest.approx(9.81 * cant_deficiency(v, r, h) / 1.5, rel=1e-12)
    # 160 km/h in a 1000-m curve with 100 mm cant: 44.44^2 * 1.5 / (9.81 * 1000) - 0.1 = 0.202 m
    assert cant_deficiency(160 / 3.6, 1000.0, 0.1) == pytest.approx(0.2020, abs=1e-4)


def test_the_example_curves_pass_and_a_speed_in_kmh_is_named():
    # the example set's curves: 64-98 mm cant deficiency, well inside the bound
    for v, r, h in ((36.0, 1000.0, 0.1), (25.0, 500.0, 0.1), (19.0, 300.0, 0.12)):
        assert curve_speed_problem(v, r, h) == ""
    # 60 km/h typed as 60 m/s in R 1000 / 100 mm: 3.6 - 0.654 = 2.95 m/s^2 > 2.5
    text = curve_speed_problem(60.0, 1000.0, 0.1)
    assert "2.95 m/s^2" in text and "km/h" in text and "16.67" in text, text
    assert f"at most {MAX_UNBALANCED_ACCELERATION:g} m/s^2" in text


def test_a_speed_too_high_even_in_kmh_gets_no_unit_hint():
    # 100 in a 60-m curve without cant: 100/3.6 m/s still gives 12.9 m/s^2
    text = curve_speed_problem(100.0, 60.0, 0.0)
    assert text and "km/h" not in text and "lower the speed" in text, text


def test_the_bound_is_above_every_layout_limit():
    # 300 mm cant deficiency (the tilting-train limit of EN 13803 / UIC 705) on standard gauge
    assert 9.81 * 0.300 / 1.5 < MAX_UNBALANCED_ACCELERATION
