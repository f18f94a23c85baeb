"""EN 15302 equivalent conicity (integral method) and harmonic linearisation."""

import numpy as np
import pytest

from railwear.analysis.conicity import (ConicityError, conicity_from_table, equilibrium, equivalent_conicity,
                                        equivalent_conicity_curve, harmonic_conicity)


@pytest.mark.parametrize("tan_g", [0.02, 0.15, 0.4])
@pytest.mark.parametrize("amp", [1e-3, 3e-3, 5e-3])
def test_linear_delta_r_gives_tan_gamma_exactly(tan_g, amp):
    """Klingel: dr = 2 tan(g) y -> tan(g_e) = tan(g) at every amplitude (both methods)."""
    y = np.linspace(-8e-3, 8e-3, 161)
    dr = 2 * tan_g * y
    assert equivalent_conicity(y, dr, amp) == pytest.approx(tan_g, rel=1e-8)
    assert harmonic_conicity(y, dr, amp) == pytest.approx(tan_g, rel=1e-8)


def test_offset_delta_r_oscillates_about_its_zero():
    """A constant radius difference moves the equilibrium, not the conicity."""
    y = np.linspace(-10e-3, 10e-3, 201)
    dr = 2 * 0.1 * (y + 2e-3)
    assert equilibrium(y, dr) == pytest.approx(-2e-3, abs=1e-12)
    assert equivalent_conicity(y, dr, 3e-3) == pytest.approx(0.1, rel=1e-8)


def test_cubic_delta_r_against_the_closed_form_period():
    """dr = 2 (a y + c y^3): the potential is a y^2 + c y^4 / 2 and the half period integral
    is evaluated independently with scipy quad on the substitution y = A sin t."""
    from scipy.integrate import quad

    a, c, amp = 0.1, 2.0e3, 4e-3
    y = np.linspace(-8e-3, 8e-3, 16001)
    dr = 2 * (a * y + c * y**3)

    def w(x):
        return a * x**2 + 0.5 * c * x**4

    integral, _ = quad(lambda t: amp * np.cos(t) / np.sqrt(w(amp) - w(amp * np.sin(t))), -np.pi / 2, np.pi / 2)
    expected = (np.pi / integral) ** 2
    # linear interpolation of dr on a 1 um grid: error ~ (h/A)^2 ~ 1e-7
    assert equivalent_conicity(y, dr, amp) == pytest.approx(expected, rel=1e-6)
    assert expected > a  # a stiffening dr gives a higher conicity at larger amplitude


def test_amplitude_is_half_the_peak_to_peak_motion_for_asymmetric_delta_r():
    """dr = 2 a y for y > 0 and 2 b y for y < 0: the motion is two half-ellipses; with
    y_max = A_+ and y_min = -A_-, W equal gives a A_+^2 = b A_-^2 and the half wavelength is
    (pi / 2)(1 / sqrt(a) + 1 / sqrt(b)) in units of sqrt(e r0)."""
    a, b, amp = 0.2, 0.05, 3e-3
    y = np.linspace(-15e-3, 15e-3, 3001)
    dr = np.where(y > 0, 2 * a * y, 2 * b * y)
    integral = 0.5 * np.pi * (1 / np.sqrt(a) + 1 / np.sqrt(b))
    assert equivalent_conicity(y, dr, amp) == pytest.approx((np.pi / integral) ** 2, rel=1e-8)


def test_amplitude_inside_a_dead_band_gives_zero():
    """dr = 0 for |y| < 1.7 mm (EN 15302 case E4): no restoring inside, tan(g_e) = 0."""
    y = np.linspace(-5e-3, 5e-3, 101)
    dr = np.where(np.abs(y) > 1.75e-3, 2 * 0.3 * y, 0.0)
    assert equivalent_conicity(y, dr, 1e-3) == 0.0
    assert equivalent_conicity(y, dr, 3e-3) > 0.1


def test_errors_name_the_value():
    y = np.linspace(-5e-3, 5e-3, 11)
    with pytest.raises(ConicityError, match="amplitude must be > 0"):
        equivalent_conicity(y, 0.2 * y, 0.0)
    with pytest.raises(ConicityError, match="exceeds the range"):
        equivalent_conicity(y, 0.2 * y, 6e-3)
    with pytest.raises(ConicityError, match="no zero crossing"):
        equivalent_conicity(y, 0.2 * y + 1.0, 1e-3)
    with pytest.raises(ConicityError, match="not finite"):
        equivalent_conicity(np.append(y, np.nan), np.append(0.2 * y, 0.0), 1e-3)
    assert np.isnan(equivalent_conicity_curve(y, 0.2 * y, [1e-3, 9e-3])[1])


def test_conicity_from_table(standard_geometry):
    tb = standard_geometry.table()
    te = conicity_from_table(tb, 3e-3)
    th = conicity_from_table(tb, 3e-3, method="harmonic")
    assert 0.1 < te < 0.3 and abs(te - th) < 0.02
    with pytest.raises(ConicityError, match="method"):
        conicity_from_table(tb, 3e-3, method="regression")
