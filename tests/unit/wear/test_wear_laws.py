"""Wear laws: energy balance, spreading over the patch width, remapping, USFD, Archard map."""


import numpy as np
import pytest

from railwear.contact.creep_laws import get_law
from railwear.contact.fastsim import fastsim
from railwear.contact.fields import TractionField, uniform_slip_field
from railwear.wear.laws import (
    ArchardWear,
    FrictionalEnergyWear,
    MildSevereWear,
    USFDWear,
    WearLawInputError,
    WearMap,
    contact_field,
    usfd_wear_coefficient,
)

A, B, N, MU, G, NU, V = 6.304e-3, 12.61e-3, 106.7e3, 0.33, 82e9, 0.28, 20.0
PROFILE = np.linspace(-0.04, 0.04, 801)  # lateral nodes, 0.1 mm apart [m]
CONTACT = 0.0051


@pytest.fixture(scope="module")
def fast_field():
    return fastsim(2e-3, 1e-3, 0.5, A, B, N, MU, G, NU, speed=V).field


def test_frictional_energy_worn_area_is_beta_energy_per_metre(fast_field):
    # Worn volume per rolled metre = beta * P / V (eq. 7 integrated over one passage); the
    # conservative remap keeps it to rounding (1e-12).
    beta = 1e-12
    law = FrictionalEnergyWear(beta)
    dist = law.wear_depth(fast_field, CONTACT, PROFILE)
    expected = beta * fast_field.total_power / V
    assert dist.strip_worn_area == pytest.approx(expected, rel=1e-12, abs=0)
    assert dist.worn_area == pytest.approx(expected, rel=1e-12, abs=0)


def test_depth_spread_over_patch_width_not_a_point(fast_field):
    dist = FrictionalEnergyWear(1e-12).wear_depth(fast_field, CONTACT, PROFILE)
    inside = np.abs(PROFILE - CONTACT) < B - 1e-4
    outside = np.abs(PROFILE - CONTACT) > B + 1e-4
    assert np.all(dist.depth[outside] == 0)
    # Worn over (nearly) the whole width: > 90 % of the nodes under the patch see wear.
    assert np.mean(dist.depth[inside] > 0) > 0.9
    # And not concentrated: the largest node carries < 5 % of the area (a point load would be 100 %).
    cell = PROFILE[1] - PROFILE[0]
    assert dist.depth.max() * cell < 0.05 * dist.worn_area


def test_orientation_mirrors_and_remap_is_conservative_on_uneven_grid(fast_field):
    law = FrictionalEnergyWear(1e-12)
    plus = law.wear_depth(fast_field, 0.0, PROFILE)
    minus = law.wear_depth(fast_field, 0.0, PROFILE, orientation=-1)
    np.testing.assert_allclose(minus.depth, plus.depth[::-1], rtol=1e-9, atol=1e-22)
    rng = np.random.default_rng(3)
    uneven = np.sort(rng.uniform(-0.03, 0.03, 97))
    d = law.wear_depth(fast_field, 0.002, uneven)
    assert d.worn_area == pytest.approx(plus.worn_area, rel=1e-12, abs=0)


def test_closed_form_surrogate_spreads_like_strip_load():
    # Closed-form laws: the uniform-slip surrogate spreads energy like the strip load
    # int p dx ~ 1 - (y/b)^2 (Hertz). Compare the strip depths with that shape (midpoint
    # sampling of the sqrt-pressure on 60 cells: 2 % of the peak).
    law = get_law("polach")
    r = law.forces(2e-3, 0, 0, N, A, B, MU, G, NU, speed=V)
    field = contact_field(r, A, B, N, V, nx=60, ny=60)
    assert field.total_power == pytest.approx(r.power, rel=1e-12, abs=0)
    dist = FrictionalEnergyWear(1e-12).wear_depth(field, 0.0, PROFILE)
    shape = 1 - (field.y / B) ** 2
    expected = shape / (np.sum(shape) * field.dy) * (1e-12 * r.power / V)
    np.testing.assert_allclose(dist.strip_depth, expected, rtol=0, atol=0.02 * expected.max())


def test_archard_constant_k_matches_direct_sum(fast_field):
    k, hardness = 1e-4, 3e9
    law = ArchardWear(hardness, k=k)
    dist = law.wear_depth(fast_field, 0.0, PROFILE)
    slide = np.hypot(fast_field.slip_velocity_x, fast_field.slip_velocity_y)
    expected = k / hardness * np.sum(fast_field.pressure * slide * fast_field.cell_area) / V
    assert dist.worn_area == pytest.approx(expected, rel=1e-12, abs=0)
    # Where the patch slides |t| = mu p, so Archard with k = beta mu H is the frictional-energy
    # law. Not cell by cell (FASTSIM's power uses the step-mean traction and books the exit
    # step on the last cell), but in total to the grid error: 3.3 % on 50x50, allow 5 %.
    beta = 2e-13
    arch = ArchardWear(hardness, k=beta * MU * hardness).wear_depth(fast_field, 0.0, PROFILE)
    energy = FrictionalEnergyWear(beta).wear_depth(fast_field, 0.0, PROFILE)
    assert arch.worn_area == pytest.approx(energy.worn_area, rel=0.05, abs=0)


def test_wear_map_lookup_and_use(fast_field):
    wmap = WearMap(velocity_edges=[0.0, 0.2, 0.7, 10.0], pressure_edges=[0.0, 1e9, 5e9],
                   k_values=[[1e-4, 3e-3], [5e-4, 3e-3], [2e-3, 4e-2]])
    k = wmap.lookup(np.array([0.1, 0.1, 0.5, 5.0, 50.0, 0.1]), np.array([5e8, 2e9, 5e8, 5e8, 5e8, 9e9]))
    np.testing.assert_array_equal(k, [1e-4, 3e-3, 5e-4, 2e-3, 2e-3, 3e-3])  # last two clamped
    law = ArchardWear(3e9, wear_map=wmap)
    rate = law.retreat_rate(fast_field)
    slide = np.hypot(fast_field.slip_velocity_x, fast_field.slip_velocity_y)
    np.testing.assert_allclose(rate, wmap.lookup(slide, fast_field.pressure) * fast_field.pressure * slide / 3e9)
    with pytest.raises(WearLawInputError, match="k_values has shape"):
        WearMap([0, 1], [0, 1, 2], [[1.0]])
    with pytest.raises(WearLawInputError, match="exactly one"):
        ArchardWear(3e9)


def test_usfd_coefficient_published_values_and_continuity():
    # Published fit (Lewis & Dwyer-Joyce 2004): 5.3 x, 55.0, 61.9 x - 4778.7.
    x = np.array([5.0, 10.0, 50.0, 77.0, 100.0, 200.0])
    np.testing.assert_allclose(usfd_wear_coefficient(x), [26.5, 53.0, 55.0, 55.0, 1411.3, 7601.3])
    np.testing.assert_allclose(usfd_wear_coefficient(x, continuous=False), [26.5, 53.0, 55.0, 55.0, 1411.3, 7601.3])
    fine = np.linspace(0, 150, 300001)
    k = usfd_wear_coefficient(fine)
    assert np.max(np.abs(np.diff(k))) < 61.9 * (fine[1] - fine[0]) * 1.0001  # Lipschitz: no jump
    assert np.all(np.diff(k) >= 0)
    published = usfd_wear_coefficient(fine, continuous=False)
    differs = np.abs(k - published) > 1e-9
    x_diff = fine[differs]
    assert np.all(((x_diff > 10.37) & (x_diff < 10.4)) | ((x_diff > 77.2) & (x_diff < 78.1)))
    assert np.max(np.abs(np.diff(published))) > 50  # the published fit does jump at 77.2


def test_usfd_depth_from_uniform_field():
    # Uniform T-gamma/A = 50 N/mm^2 over the patch: K = 55 ug/(m mm^2) everywhere, so one
    # passage removes K * 2A(y) / rho at each strip (mass per rolled metre per area times
    # the time under the patch).
    field = uniform_slip_field(A, B, N, -1.0, 0.0, 1.0, V, nx=20, ny=20)
    dens = np.full_like(field.pressure, 50e6 * V)  # P = (T-gamma/A) V
    f2 = TractionField(**{**field.__dict__, "power_density": dens})
    dist = USFDWear().wear_depth(f2, 0.0, PROFILE)
    half = A * np.sqrt(1 - (field.y / B) ** 2)
    expected = 55.0 * 1e-3 * 2 * half / 7850.0
    np.testing.assert_allclose(dist.strip_depth, expected, rtol=1e-12)


def test_mild_severe_switches_at_threshold(fast_field):
    tg = fast_field.power_density / V
    threshold = float(np.median(tg[tg > 0]))
    law = MildSevereWear(threshold, beta_mild=1e-13, beta_severe=1e-11)
    rate = law.retreat_rate(fast_field)
    below = (tg > 0) & (tg < threshold)
    above = tg >= threshold
    np.testing.assert_allclose(rate[below], 1e-13 * fast_field.power_density[below])
    np.testing.assert_allclose(rate[above], 1e-11 * fast_field.power_density[above])
    assert below.any() and above.any()


@pytest.mark.parametrize("make, word", [(lambda: FrictionalEnergyWear(-1.0), "beta"),
                                        (lambda: USFDWear(density=0.0), "density"),
                                        (lambda: MildSevereWear(0.0, 1e-13, 1e-12), "threshold")])
def test_bad_parameters(make, word):
    with pytest.raises(WearLawInputError, match=word):
        make()


def test_bad_profile_grid(fast_field):
    with pytest.raises(WearLawInputError, match="increasing"):
        FrictionalEnergyWear(1e-12).wear_depth(fast_field, 0.0, PROFILE[::-1])
