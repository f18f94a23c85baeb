"""Periodic surfaces: interpolation, smoothness, periodicity, and the trigonometric fit."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from railwear.surfaces.periodic import (
    PeriodicSplineSurface,
    SurfaceError,
    TrigonometricSurface,
    make_surface,
    node_angles,
)
from railwear.surfaces.shapes import centred_cubic_bspline, trough_radius


def test_spline_interpolates_the_nodes():
    values = trough_radius(node_angles(256))
    surface = PeriodicSplineSurface(values)
    # Interpolation is exact up to the FFT solve's rounding (1e-15 relative on 0.5 m).
    np.testing.assert_allclose(surface.radius(surface.angles), values, rtol=0, atol=1e-15)


def test_spline_is_periodic_and_c2_at_a_knot():
    rng = np.random.default_rng(1)
    surface = PeriodicSplineSurface(0.5 + 1e-5 * rng.standard_normal(64))
    assert surface.radius(0.3) == pytest.approx(surface.radius(0.3 + 2 * math.pi), abs=1e-15)
    assert surface.radius(0.3) == pytest.approx(surface.radius(0.3 - 4 * math.pi), abs=1e-15)
    knot = surface.angles[10]
    eps = 1e-4
    # One-sided second differences across a knot agree for a C2 function (O(eps) apart).
    left = (surface.radius(knot) - 2 * surface.radius(knot - eps) + surface.radius(knot - 2 * eps)) / eps**2
    right = (surface.radius(knot + 2 * eps) - 2 * surface.radius(knot + eps) + surface.radius(knot)) / eps**2
    scale = np.max(np.abs(np.diff(surface.values, 2))) / (2 * math.pi / 64) ** 2
    assert abs(left - right) < 0.05 * scale


def test_spline_converges_at_fourth_order_on_a_smooth_function():
    fine = np.linspace(0, 2 * math.pi, 5001)
    exact = 0.5 + 1e-4 * np.cos(3 * fine) + 2e-5 * np.sin(7 * fine)
    errors = []
    for n in (64, 128, 256):
        tau = node_angles(n)
        surface = PeriodicSplineSurface(0.5 + 1e-4 * np.cos(3 * tau) + 2e-5 * np.sin(7 * tau))
        errors.append(np.max(np.abs(surface.radius(fine) - exact)))
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    # Cubic spline interpolation error is O(h^4).
    assert np.all(orders > 3.7), orders


def test_trigonometric_surface_reproduces_its_own_order_exactly():
    tau = node_angles(128)
    values = 0.5 + 3e-6 * np.cos(4 * tau) - 2e-6 * np.sin(9 * tau) + 1e-6 * np.cos(10 * tau + 0.3)
    surface = TrigonometricSurface(values, order=10)
    x = np.linspace(-1, 7, 333)
    exact = 0.5 + 3e-6 * np.cos(4 * x) - 2e-6 * np.sin(9 * x) + 1e-6 * np.cos(10 * x + 0.3)
    np.testing.assert_allclose(surface.radius(x), exact, rtol=0, atol=1e-15)


def test_trigonometric_surface_rings_on_the_trough():
    values = trough_radius(node_angles(1024))
    surface = TrigonometricSurface(values, order=10)
    error = surface.radius(surface.angles) - values
    # Gibbs-like misfit: N = 10 cannot resolve a 0.2 rad trough (paper Fig. 10c);
    # it misses the 75 um extremum by more than 10 um.
    assert np.max(np.abs(error)) > 10e-6


def test_same_interface_for_both_representations():
    values = trough_radius(node_angles(64))
    for surface in (make_surface("bspline", values), make_surface("trigonometric", values, order=5)):
        rebuilt = surface.with_values(values + 1e-6)
        assert type(rebuilt) is type(surface)
        assert rebuilt.options() == surface.options()
        assert rebuilt.coefficients.flags.c_contiguous


@pytest.mark.parametrize(
    "values, match",
    [
        (np.full(4, 0.5), "at least 8 nodes"),
        (np.array([0.5] * 10 + [np.nan]), "node 10 is nan"),
        (np.array([0.5] * 10 + [-0.1]), "node 10 is -0.1 m"),
        (np.ones((3, 10)), "1-D"),
    ],
)
def test_bad_values_are_rejected_with_the_node(values, match):
    with pytest.raises(SurfaceError, match=match):
        PeriodicSplineSurface(values)


def test_unknown_representation_lists_the_allowed_ones():
    with pytest.raises(SurfaceError, match="allowed: bspline, tread, trigonometric"):
        make_surface("fourier", np.full(16, 0.5))


def test_trough_matches_the_spec():
    assert trough_radius(math.pi) == pytest.approx(0.5 - 75e-6, abs=1e-18)
    assert trough_radius(math.pi + 0.2) == pytest.approx(0.5, abs=1e-18)
    # B(1/2) = (1/6) / (2/3) = 1/4 of the depth at half the half-width.
    assert trough_radius(math.pi + 0.1) == pytest.approx(0.5 - 75e-6 / 4, abs=1e-18)
    assert centred_cubic_bspline(0.0) == pytest.approx(1.0)


@settings(max_examples=40, deadline=None)
@given(st.floats(-50.0, 50.0, allow_nan=False))
def test_kernel_matches_a_direct_bspline_sum(tau):
    rng = np.random.default_rng(3)
    values = 0.5 + 1e-5 * rng.standard_normal(32)
    surface = PeriodicSplineSurface(values)
    n = values.size
    h = 2 * math.pi / n
    # Direct sum over all (periodically repeated) centred cubic B-splines; B(0) = 2/3 unscaled.
    # Reduce tau exactly (fmod is exact) before subtracting: at |tau| ~ 50 the subtraction
    # would cost 1e-14 m in this reference, because each term is ~0.5 m times a weight.
    reduced = math.fmod(tau, 2 * math.pi)
    offsets = (reduced - surface.angles + math.pi) % (2 * math.pi) - math.pi
    direct = np.sum(surface.coefficients * centred_cubic_bspline(offsets / (2 * h)) * (2 / 3))
    # The kernel's error is (c_i - mean c) * dw/dx * dx ~ 1e-5 m * 1e-14: rounding level.
    assert surface.radius(tau) == pytest.approx(direct, abs=2e-15)
