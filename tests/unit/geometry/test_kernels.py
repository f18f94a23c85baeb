"""Numba contact kernels against the plain numpy/scipy reference and exact interpolation."""

import numpy as np
import pytest

from railwear.geometry import kernels as K
from railwear.geometry.reference import reference_contact


def test_hermite_reproduces_cubics_exactly():
    x0, h = -0.3, 0.05
    x = x0 + h * np.arange(20)
    f = 2 * x**3 - x**2 + 0.5 * x - 1
    df = 6 * x**2 - 2 * x + 0.5
    for xq in np.linspace(x[0], x[-1], 37):
        v, d = K.hermite(x0, h, f, df, xq)
        assert v == pytest.approx(2 * xq**3 - xq**2 + 0.5 * xq - 1, abs=1e-13)
        assert d == pytest.approx(6 * xq**2 - 2 * xq + 0.5, abs=1e-11)
    assert np.isnan(K.hermite(x0, h, f, df, x[-1] + 1e-3)[0])
    assert np.isnan(K.hermite(x0, h, f, df, np.nan)[0])


@pytest.mark.parametrize("y", [-9.5e-3, -6.25e-3, -4.0e-3, -0.1e-3, 0.0, 0.3e-3, 2.5e-3, 4.9e-3, 6.1e-3, 8.0e-3])
def test_kernel_matches_numpy_scipy_reference(standard_geometry, y):
    """Same model, independent search: vectorised numpy scan + scipy bounded minimiser + brentq
    for the roll. Tolerances: the roll is well conditioned (1e-10 rad); where the flange meets
    the gauge corner the profiles are nearly conformal, the gap is flat along the wheel and the
    contact coordinate is fixed only to ~1e-7 m, so delta_r to 1e-8 m."""
    c = standard_geometry.contact(y)
    ref = reference_contact(standard_geometry, y)
    assert float(c["roll_angle"]) == pytest.approx(ref["roll"], abs=1e-10)
    assert float(c["delta_r"]) == pytest.approx(ref["delta_r"], abs=1e-8)
    assert float(c["wheel_contact"].sel(side="right")) == pytest.approx(ref["wheel_contact_right"], abs=2e-7)
    assert float(c["wheel_contact"].sel(side="left")) == pytest.approx(ref["wheel_contact_left"], abs=2e-7)


@pytest.mark.parametrize("y", [-5e-3, 1e-3, 4e-3])
def test_kernel_matches_reference_with_yaw(standard_geometry, y):
    yaw = 2.4e-3 * y * 1e3  # Manchester benchmark: 2.4 mrad per mm of shift
    c = standard_geometry.contact(y, yaw=yaw)
    ref = reference_contact(standard_geometry, y, yaw=yaw)
    assert float(c["delta_r"]) == pytest.approx(ref["delta_r"], abs=1e-9)
    assert float(c["wheel_contact"].sel(side="right")) == pytest.approx(ref["wheel_contact_right"], abs=2e-7)


def test_yaw_moves_the_contact_along_the_track(standard_geometry):
    """With yaw the contact leads the wheel centre by x = r tan(delta) tan(yaw) to first order
    (the wheel normal must be perpendicular to the rail, eq. 5); zero yaw gives x = 0."""
    y, yaw = 3e-3, 7.2e-3
    c0 = standard_geometry.contact(y)
    c = standard_geometry.contact(y, yaw=yaw)
    assert np.all(c0["contact_x"].values == 0.0)
    row = c.sel(side="right")
    slope = np.tan(float(row["contact_angle"]))
    expected = float(row["rolling_radius"]) * slope * np.tan(yaw)
    assert float(row["contact_x"]) == pytest.approx(expected, rel=0.05)
