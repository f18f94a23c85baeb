"""WheelsetGeometry API: jumps, second contact points, tables, caching, input validation."""

import numpy as np
import pytest

from railwear.geometry import GeometryError, WheelsetGeometry, default_shifts, find_jumps, flange_contact_onset
from railwear.profiles import s1002, uic60


def test_default_table_grid_and_units(standard_geometry):
    tb = standard_geometry.table()
    y = tb["y"].values
    assert y.size == 481 and y[0] == pytest.approx(-12e-3) and y[-1] == pytest.approx(12e-3)
    assert np.allclose(np.diff(y), 0.05e-3)
    for name, var in tb.data_vars.items():
        assert "units" in var.attrs, name
    assert tb["delta_r"].attrs["units"] == "m"
    assert standard_geometry.table() is tb  # cached


def test_jumps_are_switches_between_two_minima(standard_geometry):
    """At a located jump the distance function has two minima of equal height: the table row
    just before reports the other point as a second contact within the gap tolerance."""
    tb = standard_geometry.table()
    jumps = [j for j in find_jumps(standard_geometry, tb) if j.side == "right"]
    assert len(jumps) >= 2
    for j in jumps:
        assert abs(j.y_after - j.y_before) <= 2e-8
        assert abs(j.wheel_after - j.wheel_before) > 1e-3
        c = standard_geometry.contact(j.y_before)
        row = c.sel(side="right")
        assert bool(row["has_second"])
        assert float(row["second_gap"]) < 1e-7  # the jump is located to 1e-8 m in y
        assert float(row["second_wheel_contact"]) == pytest.approx(j.wheel_after, abs=1e-4)
    # the mirrored jumps appear on the left wheel at -y
    left = sorted(j.y_before for j in find_jumps(standard_geometry, tb) if j.side == "left")
    right = sorted(-j.y_after for j in jumps)
    assert np.allclose(left, right, atol=2e-8)


def test_flange_contact_onset_is_after_the_flangeway_clearance(standard_geometry):
    """Flangeway clearance of S1002 (Sd = 32.5 mm) in 1435/1360 track is about
    (1435 - 1360 - 2 * 32.5) / 2 = 5 mm at 10 mm height; flange contact begins beyond it."""
    tb = standard_geometry.table()
    y_on = flange_contact_onset(tb, "right")
    assert 5e-3 < y_on < 7e-3
    assert flange_contact_onset(tb, "left") == pytest.approx(-y_on)
    assert float(tb["contact_angle"].sel(side="right").sel(y=y_on, method="nearest")) > np.radians(60)


def test_contact_is_one_table_row(standard_geometry):
    c = standard_geometry.contact(2e-3)
    tb = standard_geometry.table(np.array([2e-3]))
    assert float(c["delta_r"]) == pytest.approx(float(tb["delta_r"][0]), abs=1e-15)


def test_different_left_and_right_radii_add_to_delta_r():
    """EN 15302 E5-E8 style: the right wheel 1 mm larger. On a cone over circular rails the
    radius difference dr0 makes the wheelset roll, which feeds back like a lateral shift
    (see test_exact_geometry): dr(0) = dr0 / (1 - (r0 + R_rail) tan(g) / b)."""
    from railwear.profiles import circular_rail, conical_wheel

    g = WheelsetGeometry(conical_wheel(0.05), circular_rail(0.08), radius=0.459, radius_right=0.460)
    b = 1.435 / 2 + np.sqrt(0.08**2 - 0.066**2) - 0.08 * 0.05
    kappa = (0.4595 + 0.08) * 0.05 / b
    assert float(g.contact(0.0)["delta_r"]) == pytest.approx(1e-3 / (1 - kappa), rel=1e-3)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"gauge": 1435.0}, "gauge = 1435.0"),
        ({"flange_back": 1.5}, "flange_back = 1.5 m must be smaller"),
        ({"radius": -0.46}, "radius = -0.46"),
        ({"inclination": 0.5}, "inclination"),
        ({"wheel_step": 0.0}, "wheel_step"),
    ],
)
def test_invalid_wheelset_inputs_name_the_value(kwargs, match):
    with pytest.raises(GeometryError, match=match):
        WheelsetGeometry(s1002(step_mm=1.0), uic60(step_mm=1.0), **kwargs)


def test_profiles_of_the_wrong_kind_are_rejected():
    with pytest.raises(GeometryError, match="wheel must be a wheel Profile"):
        WheelsetGeometry(uic60(), uic60())


def test_bad_shifts_are_rejected(standard_geometry):
    with pytest.raises(GeometryError, match="beyond 50 mm"):
        standard_geometry.table(np.array([0.0, 0.1]))
    with pytest.raises(GeometryError, match="finite"):
        standard_geometry.table(np.array([np.nan]))
    with pytest.raises(GeometryError, match="step > 0"):
        default_shifts(0.0, 1e-3, 0.0)


def test_distance_function_minimum_is_the_contact(standard_geometry):
    u, d = standard_geometry.distance_function(3e-3)
    c = standard_geometry.contact(3e-3)
    assert np.nanmin(d) == 0.0
    assert u[np.nanargmin(d)] == pytest.approx(float(c["wheel_contact"].sel(side="right")), abs=2e-4)
