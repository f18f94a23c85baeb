"""FASTSIM: numpy reference, strip-theory limit, grid convergence, bounds, power balance."""

import math

import numpy as np
import pytest
from scipy.integrate import quad

from railwear.contact.errors import ContactInputError
from railwear.contact.fastsim import fastsim, fastsim_flexibility_kernel, fastsim_forces_kernel, fastsim_numpy
from railwear.contact.kalker import kalker_coefficients

# The case (a heavily loaded tread contact).
A, B, N, MU, G, NU = 6.304e-3, 12.61e-3, 106.7e3, 0.33, 82e9, 0.28
C11, C22, C23 = kalker_coefficients(A, B, NU)


def strip_theory_fx(xi, bound):
    """|Fx| of the continuous simplified theory for pure xi, strip by strip in closed form.

    Per strip of half-length A(y): adhesion from the leading edge with |t| = m (A - x),
    m = |xi|/L1, until it meets the bound mu p; beyond, |t| = mu p (slip sets in at the trailing
    edge and stays). Integrated over y with scipy.quad: independent of the FASTSIM grid.
    """
    m = abs(xi) / (8 * A / (3 * C11 * G))

    def strip(y):
        half = A * math.sqrt(max(1 - (y / B) ** 2, 0.0))
        if half == 0.0:
            return 0.0
        if bound == "parabolic":
            c = 2 * MU * N / (math.pi * A**3 * B)  # mu p = c (half^2 - x^2)
            xs = min(m / c - half, half)
            slip = c * (half**2 * (xs + half) - (xs**3 + half**3) / 3)
        else:
            c = 3 * MU * N / (2 * math.pi * A**2 * B)  # mu p = c sqrt(half^2 - x^2)
            xs = half * (m**2 - c**2) / (m**2 + c**2)
            prim = lambda x: 0.5 * (x * math.sqrt(max(half**2 - x**2, 0.0)) + half**2 * math.asin(x / half))
            slip = c * (prim(xs) - prim(-half))
        return m * (half - xs) ** 2 / 2 + slip

    value, _ = quad(strip, -B, B, epsabs=0, epsrel=1e-11, limit=200)
    return value


@pytest.mark.parametrize("bound", ["elliptical", "parabolic"])
@pytest.mark.parametrize("creep", [(1e-3, 0.0, 0.0), (4e-4, -7e-4, 0.0), (3e-4, 2e-4, 0.8), (0.0, 0.0, -2.0)])
def test_kernel_equals_numpy_reference(bound, creep):
    # Same algorithm, two codes: agreement to rounding (1e-10 relative of mu N).
    xi, eta, phi = creep
    flex = fastsim_flexibility_kernel(xi, eta, phi, A, B, G, NU)
    ref = fastsim_numpy(xi, eta, phi, A, B, N, MU, flex, 3.0, bound == "elliptical", 30, 40)
    got = fastsim(xi, eta, phi, A, B, N, MU, G, NU, speed=3.0, nx=30, ny=40, bound=bound)
    # The numpy version omits the exit half-step in the power; compare forces only, and the
    # power of the slip cells except the last column.
    np.testing.assert_allclose([got.fx, got.fy], ref[:2], rtol=0, atol=1e-10 * MU * N)
    assert got.mz == pytest.approx(ref[2], abs=1e-10 * MU * N * A)
    fk = fastsim_forces_kernel(xi, eta, phi, A, B, N, MU, G, NU, 3.0, bound == "elliptical", 30, 40)
    assert fk == pytest.approx((got.fx, got.fy, got.mz, got.power), rel=1e-12, abs=1e-12)


@pytest.mark.parametrize("bound", ["elliptical", "parabolic"])
@pytest.mark.parametrize("xi", [4e-4, 1.2e-3, 3.2e-3])
def test_converges_to_strip_theory(bound, xi):
    # Grid refinement: the error against the closed-form strip theory must fall and be below
    # 0.3 % of the force at 80x80 (first-order scheme; observed ~0.1 %).
    ref = strip_theory_fx(xi, bound)
    errors = []
    for n in (10, 20, 40, 80):
        r = fastsim(xi, 0.0, 0.0, A, B, N, MU, G, NU, nx=n, ny=n, bound=bound)
        errors.append(abs(abs(r.fx) - ref) / ref)
    assert errors[-1] < 3e-3, errors
    assert errors[-1] < errors[0] / 4, errors


def test_bounds_same_slope_then_documented_difference():
    # Adhesion does not see the pressure: both bounds give Kalker's slope at small creepage.
    small = [fastsim(1e-7, 0, 0, A, B, N, MU, G, NU, bound=bd).fx for bd in ("elliptical", "parabolic")]
    assert small[0] == pytest.approx(small[1], rel=1e-12)
    # Parabolic: full sliding from xi_sat = 32 mu N/(3 pi a b C11 G) on (docstring), |Fx| = mu N.
    xi_sat = 32 * MU * N / (3 * math.pi * A * B * C11 * G)
    par = fastsim(1.02 * xi_sat, 0, 0, A, B, N, MU, G, NU, bound="parabolic")
    assert par.field.sliding.all()
    assert abs(par.fx) == pytest.approx(MU * N, rel=1e-12)
    below = fastsim(0.8 * xi_sat, 0, 0, A, B, N, MU, G, NU, bound="parabolic")
    assert not below.field.sliding.all()
    # Elliptical: an adhesion zone at the leading edge remains, |Fx| < mu N (by > 0.1 %).
    ell = fastsim(1.02 * xi_sat, 0, 0, A, B, N, MU, G, NU, bound="elliptical")
    assert not ell.field.sliding[:, 0].all()
    assert abs(ell.fx) < 0.999 * MU * N
    # At small creepage the elliptical bound (higher near the trailing edge) slips less.
    e, p = (fastsim(4e-4, 0, 0, A, B, N, MU, G, NU, bound=bd) for bd in ("elliptical", "parabolic"))
    assert e.field.sliding.sum() < p.field.sliding.sum()
    assert abs(e.fx) > abs(p.fx)


@pytest.mark.parametrize("bound", ["elliptical", "parabolic"])
@pytest.mark.parametrize("creep", [(4e-4, 0, 0), (2e-3, 0, 0), (0, 1.5e-3, 0), (1e-3, 1e-3, 0.5), (0, 0, 2.0), (0.05, -0.02, 1.0)])
def test_summed_power_equals_work_rate(bound, creep):
    # Continuum identity: int -t.v dA = -V (Fx xi + Fy eta + Mz phi) (the elastic term
    # integrates to zero as the traction vanishes at both edges). On 50x50 the discrete sums
    # agree to 2 % (spin cases ~1.5 %, pure creepage < 0.5 %), and the gap halves with the grid.
    xi, eta, phi = creep
    speed = 20.0
    gaps = []
    for n in (50, 100):
        r = fastsim(xi, eta, phi, A, B, N, MU, G, NU, speed=speed, nx=n, ny=n, bound=bound)
        work_rate = -speed * (r.fx * xi + r.fy * eta + r.mz * phi)
        assert r.power == pytest.approx(r.field.total_power, rel=1e-12)
        gaps.append(abs(r.power / work_rate - 1))
    assert gaps[0] < 0.02, gaps
    assert gaps[1] < 0.7 * gaps[0], gaps


def test_local_power_is_nonnegative_and_zero_in_adhesion():
    r = fastsim(1e-3, 5e-4, 0.3, A, B, N, MU, G, NU, speed=10.0)
    f = r.field
    assert (f.power_density >= 0).all()
    inner = f.power_density[:, :-1]  # the last column also carries the exit step
    assert (inner[~f.sliding[:, :-1]] == 0).all()
    # Slip opposes traction where sliding (Coulomb): t . v < 0.
    dot = f.traction_x * f.slip_velocity_x + f.traction_y * f.slip_velocity_y
    assert (dot[f.sliding] < 0).all()
    # Tractions never exceed the bound.
    assert (np.hypot(f.traction_x, f.traction_y) <= MU * f.pressure * (1 + 1e-12)).all()
    # The pressure sums to N exactly (normalised on the grid).
    assert np.sum(f.pressure * f.cell_area) == pytest.approx(N, rel=1e-12)


def test_input_errors():
    with pytest.raises(ContactInputError, match="nx"):
        fastsim(1e-3, 0, 0, A, B, N, MU, G, NU, nx=1)
    with pytest.raises(ContactInputError, match="bound"):
        fastsim(1e-3, 0, 0, A, B, N, MU, G, NU, bound="cubic")
    with pytest.raises(ContactInputError, match="normal_force"):
        fastsim(1e-3, 0, 0, A, B, 0.0, MU, G, NU)
