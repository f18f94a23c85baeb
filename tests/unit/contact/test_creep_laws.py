"""Creep-force laws: Kalker limit, saturation, spin, symmetry, power; kernels vs references."""

import math

import numpy as np
import pytest

from railwear.contact.creep_laws import (
    LAWS,
    PolachFallingFrictionLaw,
    PolachLaw,
    get_law,
    polach_kernel,
)
from railwear.contact.errors import ContactInputError
from railwear.contact.kalker import kalker_coefficients

A, B, N, MU, G, NU = 6.304e-3, 12.61e-3, 106.7e3, 0.33, 82e9, 0.28
C11, C22, C23 = kalker_coefficients(A, B, NU)
C = math.sqrt(A * B)
SATURATING = [n for n in LAWS if n != "kalker-linear"]
SPIN_LAWS = ["kalker-linear", "shen-hedrick-elkins", "polach", "fastsim"]


def kalker_linear(xi, eta, phi):
    """Kalker's linear theory written out (Kalker 1990): the reference slopes."""
    return -G * C * C * C11 * xi, -G * C * C * C22 * eta - G * C**3 * C23 * phi


def law(name):
    # polach-falling with kA = kS = 1: its small-creepage limit is Kalker's (see docstring).
    return PolachFallingFrictionLaw(k_a=1.0, k_s=1.0) if name == "polach-falling" else get_law(name)


@pytest.mark.parametrize("name", list(LAWS))
@pytest.mark.parametrize("creep", [(1e-7, 0, 0), (0, 1e-7, 0), (0, 0, 1e-5)])
def test_small_creepage_limit_is_kalker(name, creep):
    # Tolerance: 5e-4 relative. Closed-form laws deviate by O(beta) ~ 1e-4 at these creepages;
    # FASTSIM's midpoint quadrature across strips is 1/(2 ny^2) = 2e-4 off on 50 strips.
    if creep[2] and name not in SPIN_LAWS:
        pytest.skip("Vermeulen-Johnson has no spin term (documented); polach-falling: see below")
    r = law(name).forces(*creep, N, A, B, MU, G, NU, speed=10.0)
    fx, fy = kalker_linear(*creep)
    assert r.fx == pytest.approx(fx, rel=5e-4, abs=1e-9 * abs(fx + fy))
    assert r.fy == pytest.approx(fy, rel=5e-4, abs=1e-9 * abs(fx + fy))


def test_polach_reduction_factors_scale_the_slope():
    # Polach 2005: small-creepage slope is (kA + kS)/2 of Kalker's (expand atan and the first
    # term); defaults of the falling-friction law kA = 1, kS = 0.4 -> 0.7. Also spin: exact
    # Kalker for polach-falling since F_yS does not involve kA, kS.
    r = PolachFallingFrictionLaw().forces(1e-7, 0, 0, N, A, B, MU, G, NU, speed=10.0)
    assert r.fx == pytest.approx(0.7 * kalker_linear(1e-7, 0, 0)[0], rel=5e-4)
    r = PolachFallingFrictionLaw().forces(0, 0, 1e-5, N, A, B, MU, G, NU, speed=10.0)
    assert r.fy == pytest.approx(kalker_linear(0, 0, 1e-5)[1], rel=5e-4)


@pytest.mark.parametrize("name", SATURATING)
@pytest.mark.parametrize("direction", [(1, 0), (0, 1), (0.6, -0.8)])
def test_saturates_at_mu_n(name, direction):
    # At 50 % creepage every law is saturated: |F| -> mu N (mu(w) N for falling friction).
    # Polach approaches it like 1 - 2/(pi kS eps): < 1e-4 for kS = 1, 2e-3 for kS = 0.4;
    # FASTSIM keeps a tiny adhesion zone (< 1e-3).
    s = 0.5
    lw = get_law(name)
    r = lw.forces(s * direction[0], s * direction[1], 0.0, N, A, B, MU, G, NU, speed=10.0)
    mu_eff = MU
    if isinstance(lw, PolachLaw):
        mu_eff = lw.friction_at(10.0 * s, MU)
    tol = 3e-3 if name == "polach-falling" else 1e-3
    assert math.hypot(r.fx, r.fy) == pytest.approx(mu_eff * N, rel=tol)
    assert math.hypot(r.fx, r.fy) <= mu_eff * N * (1 + 1e-12)
    # Direction: FASTSIM and Polach oppose the creepage (isotropic Coulomb friction at full
    # slip); VJ and SHE keep the direction of Kalker's linear force (C11 xi, C22 eta), a known
    # property of those laws.
    if name in ("vermeulen-johnson", "shen-hedrick-elkins"):
        d = np.array([C11 * direction[0], C22 * direction[1]])
        d /= np.linalg.norm(d)
    else:
        d = np.array(direction)
    assert (r.fx * d[0] + r.fy * d[1]) / math.hypot(r.fx, r.fy) == pytest.approx(-1, abs=2e-3)


@pytest.mark.parametrize("name", SATURATING)
def test_force_never_exceeds_mu_n(name):
    lw = get_law(name)
    for xi in np.geomspace(1e-5, 1, 25):
        r = lw.forces(xi, 0.3 * xi, 0.0, N, A, B, MU, G, NU)
        assert math.hypot(r.fx, r.fy) <= MU * N * (1 + 1e-12)


def test_falling_friction_falls():
    # Beyond the peak, force decreases with creepage towards mu0 A N (Polach 2005).
    lw = PolachFallingFrictionLaw()
    f = [abs(lw.forces(xi, 0, 0, N, A, B, MU, G, NU, speed=30.0).fx) for xi in (0.01, 0.05, 0.2, 1.0)]
    assert f[0] > f[1] > f[2] > f[3]
    assert f[3] == pytest.approx(MU * N * (0.6 * math.exp(-0.6 * 30) + 0.4), rel=1e-2)


@pytest.mark.parametrize("name", SPIN_LAWS + ["polach-falling"])
@pytest.mark.parametrize("phi", [0.3, -1.5, 4.0])
def test_pure_spin_gives_lateral_force_only(name, phi):
    r = get_law(name).forces(0.0, 0.0, phi, N, A, B, MU, G, NU)
    assert abs(r.fx) <= 1e-12 * MU * N
    # Lateral force opposes the spin (Kalker: Fy = -G c^3 C23 phi at small spin), at least 1 %
    # of mu N at these spins, and bounded by mu N.
    assert -r.fy * np.sign(phi) > 0.01 * MU * N
    if name != "kalker-linear":
        assert abs(r.fy) <= MU * N


def test_vermeulen_johnson_ignores_spin_force():
    r = get_law("vermeulen-johnson").forces(0.0, 0.0, 1.0, N, A, B, MU, G, NU)
    assert r.fx == 0.0 and r.fy == 0.0


@pytest.mark.parametrize("name", list(LAWS))
@pytest.mark.parametrize("creep", [(1e-3, 0, 0), (8e-4, -6e-4, 0), (1e-3, 2e-3, 0.7), (0, 1e-3, -0.4), (0.02, 0.01, 2.0)])
def test_symmetries(name, creep):
    lw = law(name)
    xi, eta, phi = creep
    base = lw.forces(xi, eta, phi, N, A, B, MU, G, NU, speed=5.0)
    scale = MU * N
    # Odd under reversing all creepages.
    neg = lw.forces(-xi, -eta, -phi, N, A, B, MU, G, NU, speed=5.0)
    assert (neg.fx, neg.fy, neg.mz) == pytest.approx((-base.fx, -base.fy, -base.mz), abs=1e-10 * scale)
    assert neg.power == pytest.approx(base.power, rel=1e-10, abs=1e-10)
    # Mirror y -> -y: (eta, phi) change sign, Fx stays, Fy and Mz flip.
    mir = lw.forces(xi, -eta, -phi, N, A, B, MU, G, NU, speed=5.0)
    assert (mir.fx, mir.fy, mir.mz) == pytest.approx((base.fx, -base.fy, -base.mz), abs=1e-10 * scale)
    # Without spin, xi -> -xi flips Fx only.
    if phi == 0:
        flip = lw.forces(-xi, eta, 0.0, N, A, B, MU, G, NU, speed=5.0)
        assert (flip.fx, flip.fy) == pytest.approx((-base.fx, base.fy), abs=1e-10 * scale)


@pytest.mark.parametrize("name", [n for n in LAWS if n != "fastsim"])
def test_power_is_work_rate_of_forces(name):
    for creep in [(1e-3, 0, 0), (2e-3, -1e-3, 0.0), (1e-3, 1e-3, 0.5), (0.02, 0.0, -1.0)]:
        r = law(name).forces(*creep, N, A, B, MU, G, NU, speed=12.0)
        expected = -12.0 * (r.fx * creep[0] + r.fy * creep[1] + r.mz * creep[2])
        assert r.power == pytest.approx(expected, rel=1e-12)
        assert r.power >= 0


def polach_reference(xi, eta, phi, mu0, speed, k_a=1.0, k_s=1.0, ratio=1.0, decay=0.0):
    """Polach (1999, 2005) written out again in plain Python, independent of the kernel."""
    s = math.hypot(xi, eta)
    sy_c = eta + phi * A if abs(eta + phi * A) > abs(eta) else eta
    s_c = math.hypot(xi, sy_c)
    mu = mu0 * ((1 - ratio) * math.exp(-decay * speed * s_c) + ratio)
    fx = fy = 0.0
    if s > 0:
        stiff = 3 / 8 * G / A * math.sqrt((C11 * xi / s) ** 2 + (C22 * eta / s) ** 2)
        eps = 2 / 3 * stiff * math.pi * A**2 * B * s / (N * mu)
        f = 2 * N * mu / math.pi * (k_a * eps / (1 + (k_a * eps) ** 2) + math.atan(k_s * eps))
        fx, fy = -f * xi / s, -f * eta / s
    if phi:
        k = 1 + 6.3 * (1 - math.exp(-A / B))
        em = 8 / 3 * G * B * math.sqrt(A * B) / (N * mu) * C23 / k * s_c
        d = (em**2 - 1) / (em**2 + 1)
        km = abs(em) * (d**3 / 3 - d**2 / 2 + 1 / 6) - math.sqrt((1 - d**2) ** 3) / 3
        fy += 9 / 16 * A * mu * N * km * k * phi / s_c
    return fx, fy


@pytest.mark.parametrize("creep", [(1e-3, 0, 0), (2e-3, -1e-3, 0.0), (1e-3, 1e-3, 0.5), (0, 0, 3.0), (0.05, 0.01, -1.0)])
@pytest.mark.parametrize("params", [(1.0, 1.0, 1.0, 0.0), (1.0, 0.4, 0.4, 0.6), (0.3, 0.1, 0.4, 0.2)])
def test_polach_kernel_matches_reference(creep, params):
    got = polach_kernel(*map(float, creep), N, A, B, MU, G, NU, 25.0, *params)  # floats: one compiled signature
    ref = polach_reference(*creep, MU, 25.0, *params)
    assert got[:2] == pytest.approx(ref, rel=1e-12, abs=1e-9)


def test_closed_form_curves_at_issue_case():
    # Regression guard on the table in docs/contact.md: Polach (kA = kS = 1) lies within 0.5 %
    # of mu N of FASTSIM (its fit target) at the issue's creepages; VJ/SHE lie below FASTSIM
    # at 0.4..1.2e-3 (the cubic curve bends earlier) and above it at 3.2e-3.
    fast = get_law("fastsim")
    pol = get_law("polach")
    vj = get_law("vermeulen-johnson")
    for xi in (4e-4, 8e-4, 1.2e-3, 2e-3, 3.2e-3):
        f = fast.forces(xi, 0, 0, N, A, B, MU, G, NU).fx / (MU * N)
        p = pol.forces(xi, 0, 0, N, A, B, MU, G, NU).fx / (MU * N)
        v = vj.forces(xi, 0, 0, N, A, B, MU, G, NU).fx / (MU * N)
        assert abs(f - p) < 5e-3
        assert (abs(v) < abs(f)) == (xi < 2e-3) or xi == 2e-3


def test_unknown_law_and_bad_inputs():
    with pytest.raises(ContactInputError, match="unknown creep law"):
        get_law("coulomb")
    with pytest.raises(ContactInputError, match="friction"):
        get_law("polach").forces(1e-3, 0, 0, N, A, B, -0.1)
    with pytest.raises(ContactInputError, match="k_s"):
        PolachLaw(k_s=1.5)
    with pytest.raises(ContactInputError, match="normal_force"):
        get_law("shen-hedrick-elkins").forces(1e-3, 0, 0, -N, A, B, MU)


from hypothesis import given, settings, strategies as st  # noqa: E402

_creep = st.floats(-2e-2, 2e-2, allow_nan=False)
_spin = st.floats(-5.0, 5.0, allow_nan=False)
_ratio = st.floats(0.02, 50.0)


@settings(max_examples=150, deadline=None)
@given(name=st.sampled_from([n for n in LAWS if n != "fastsim"]), xi=_creep, eta=_creep, phi=_spin,
       ratio=_ratio, speed=st.floats(0.1, 100.0))
def test_random_states_obey_friction_limit_power_and_oddness(name, xi, eta, phi, ratio, speed):
    # Physics for any state: dissipation >= 0, |F| <= mu N (mu(w) N), odd under reversal.
    lw = get_law(name)
    a = math.sqrt(A * B * ratio)
    b = A * B / a
    r = lw.forces(xi, eta, phi, N, a, b, MU, G, NU, speed=speed)
    scale = speed * MU * N * (abs(xi) + abs(eta) + abs(phi) * a + 1e-12)
    assert r.power >= -1e-12 * scale
    if name != "kalker-linear":
        assert math.hypot(r.fx, r.fy) <= MU * N * (1 + 1e-12)
    neg = lw.forces(-xi, -eta, -phi, N, a, b, MU, G, NU, speed=speed)
    assert (neg.fx, neg.fy) == pytest.approx((-r.fx, -r.fy), abs=1e-9 * MU * N)
