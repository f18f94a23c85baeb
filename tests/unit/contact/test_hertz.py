"""Hertz contact: circular closed form, Johnson's ellipse relations, input errors."""

import math

import pytest
from scipy.integrate import quad
from scipy.special import ellipe, ellipk

from railwear.contact.errors import ContactInputError
from railwear.contact.hertz import contact_modulus, hertz_contact, wheel_rail_curvatures

E_STEEL = 210e9
NU = 0.28
E_STAR = contact_modulus(E_STEEL, NU, E_STEEL, NU)


def test_contact_modulus_equal_materials():
    # E* = E/(2(1 - nu^2)) for equal materials (Kalker App. E); exact algebra -> 1e-14.
    assert E_STAR == pytest.approx(E_STEEL / (2 * (1 - NU**2)), rel=1e-14)


@pytest.mark.parametrize("radius, force", [(0.3, 1e4), (0.46, 1.067e5), (0.05, 50.0)])
def test_equal_curvatures_match_circular_closed_form(radius, force):
    # Two spheres of radius R: relative radius R/2, A = B = 1/(2 R_rel) = 1/R.
    # Johnson eq. 4.22-4.23: a = (3 N R_rel/(4 E*))^(1/3), delta = a^2/R_rel, p0 = 3N/(2 pi a^2).
    r_rel = radius / 2
    res = hertz_contact(1 / radius, 1 / radius, force, E_STAR)
    a_ref = (3 * force * r_rel / (4 * E_STAR)) ** (1 / 3)
    # Same closed form reached through K(0) = E(0) = pi/2: agreement to rounding, 1e-12.
    assert res.a == pytest.approx(a_ref, rel=1e-12, abs=0)
    assert res.b == pytest.approx(a_ref, rel=1e-12, abs=0)
    assert res.approach == pytest.approx(a_ref**2 / r_rel, rel=1e-12, abs=0)
    assert res.peak_pressure == pytest.approx(3 * force / (2 * math.pi * a_ref**2), rel=1e-12, abs=0)


@pytest.mark.parametrize("big_a, big_b", [(1.0, 2.0), (1.087, 1.667), (5.0, 0.2), (1.0, 1.0 + 1e-7), (1.0, 400.0)])
def test_ellipse_satisfies_johnson_gap_relations(big_a, big_b):
    # Johnson (1985) eq. 3.xx for the ellipsoidal pressure on major semi-axis a_M, minor b_m,
    # e^2 = 1 - (b_m/a_M)^2: A_major = p0 b_m/(E* a_M^2 e^2) (K - E),
    # B_minor = p0 b_m/(E* a_M^2 e^2) ((a_M/b_m)^2 E - K): an independent route to the
    # curvatures. Tolerance 1e-9 (root-solve tolerance 1e-14 on g, cancellation in K - E).
    force = 2e4
    res = hertz_contact(big_a, big_b, force, E_STAR)
    major, minor = max(res.a, res.b), min(res.a, res.b)
    e2 = 1 - (minor / major) ** 2
    if e2 < 1e-5:
        # Circular limit: A = B = p0 pi/(4 E* a) (Johnson 3.41).
        expected = res.peak_pressure * math.pi / (4 * E_STAR * major)
        assert big_a == pytest.approx(expected, rel=1e-6, abs=0)
        assert big_b == pytest.approx(expected, rel=1e-6, abs=0)
        return
    k, e = ellipk(e2), ellipe(e2)
    fac = res.peak_pressure * minor / (E_STAR * major**2 * e2)
    curv_along_major = fac * (k - e)
    curv_along_minor = fac * ((major / minor) ** 2 * e - k)
    # The larger curvature belongs to the direction of the shorter semi-axis.
    if res.a >= res.b:
        assert big_a == pytest.approx(curv_along_major, rel=1e-9, abs=0)
        assert big_b == pytest.approx(curv_along_minor, rel=1e-9, abs=0)
    else:
        assert big_b == pytest.approx(curv_along_major, rel=1e-9, abs=0)
        assert big_a == pytest.approx(curv_along_minor, rel=1e-9, abs=0)


def test_approach_equals_centre_displacement_of_ellipsoidal_pressure():
    # delta = u_z(0) = 1/(pi E*) int p/r dA = p0/(4 E*) int_0^2pi R(theta) dtheta with
    # R(theta) = (cos^2/a^2 + sin^2/b^2)^(-1/2); independent numerical quadrature, 1e-9.
    res = hertz_contact(1.0, 3.0, 1e4, E_STAR)
    integral, _ = quad(lambda t: (math.cos(t) ** 2 / res.a**2 + math.sin(t) ** 2 / res.b**2) ** -0.5,
                       0, 2 * math.pi, epsabs=0, epsrel=1e-12)
    assert res.approach == pytest.approx(res.peak_pressure * integral / (4 * E_STAR), rel=1e-9, abs=0)


def test_swapping_curvatures_swaps_axes_and_force_scaling():
    r1 = hertz_contact(1.0, 4.0, 1e4, E_STAR)
    r2 = hertz_contact(4.0, 1.0, 1e4, E_STAR)
    assert (r1.a, r1.b) == pytest.approx((r2.b, r2.a), rel=1e-12, abs=0)
    # Semi-axes scale as N^(1/3) (Hertz); exact up to rounding.
    r3 = hertz_contact(1.0, 4.0, 8e4, E_STAR)
    assert r3.a / r1.a == pytest.approx(2.0, rel=1e-12, abs=0)
    assert r3.mean_pressure == pytest.approx(r3.normal_force / (math.pi * r3.a * r3.b))


def test_wheel_rail_curvatures():
    big_a, big_b = wheel_rail_curvatures(0.46, math.inf, 0.3)
    assert big_a == pytest.approx(0.5 / 0.46)
    assert big_b == pytest.approx(0.5 / 0.3)


@pytest.mark.parametrize("args, word", [((0.0, 1.0, 1e4, 1e11), "curvature_x"),
                                        ((1.0, -1.0, 1e4, 1e11), "curvature_y"),
                                        ((1.0, 1.0, -5.0, 1e11), "normal_force"),
                                        ((1.0, 1.0, 1e4, float("nan")), "e_star")])
def test_bad_input_names_the_value(args, word):
    with pytest.raises(ContactInputError, match=word):
        hertz_contact(*args)
    assert issubclass(ContactInputError, ValueError)


from railwear.contact.hertz import elliptic_ke_kernel, hertz_kernel  # noqa: E402


@pytest.mark.parametrize("g", [1e-6, 1e-3, 0.1, 0.5, 0.9, 0.999, 1.0])
def test_agm_elliptic_integrals_match_scipy(g):
    # AGM (numba) vs scipy's Cephes routines: 1e-13 relative.
    from scipy.special import ellipkm1

    k, e = elliptic_ke_kernel(g)
    assert k == pytest.approx(ellipkm1(g * g), rel=1e-13, abs=0)
    assert e == pytest.approx(ellipe(1 - g * g), rel=1e-13, abs=0)


@pytest.mark.parametrize("big_a, big_b", [(1.0, 1.0), (1.0, 1.0 + 1e-7), (1.087, 1.667), (5.0, 0.2), (1.0, 400.0), (3e3, 1.0)])
def test_numba_kernel_matches_scipy_version(big_a, big_b):
    # Bisection (kernel) vs brentq (scipy path): same equations, 1e-10 relative.
    ref = hertz_contact(big_a, big_b, 3e4, E_STAR)
    got = hertz_kernel(big_a, big_b, 3e4, E_STAR)
    assert got == pytest.approx((ref.a, ref.b, ref.approach, ref.peak_pressure), rel=1e-10, abs=0)
