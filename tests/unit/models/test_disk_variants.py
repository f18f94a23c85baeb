"""Variants of the disk model: wavy ground, lateral q4 with impulses, tread collection."""

import math

import numpy as np
import pytest
from pydantic import ValidationError

from railwear.integrate.inner import InnerSettings, solve
from railwear.models import disk_kernel
from railwear.models.disk import DiskModel, DiskParameters
from railwear.surfaces.periodic import PeriodicSplineSurface, TreadSurface
from railwear.wear.collection import CollectionSettings, DynamicState, WearCollector


def test_ground_height_kernel_matches_its_sum_and_statistics():
    p = DiskParameters(ground_irregularity=2e-5, ground_seed=7)
    params = p.to_array()
    k, a, phi = p.ground_harmonics_table()
    x = np.linspace(0.0, 50.0, 101)
    kernel = np.array([disk_kernel.ground_height(params, xi) for xi in x])
    direct = np.sum(a[:, None] * np.cos(k[:, None] * x[None, :] + phi[:, None]), axis=0)
    np.testing.assert_allclose(kernel, direct, atol=1e-18)
    # Distinct harmonics of the base length: over one period the variance is sum a^2 / 2
    # = sigma^2 exactly, and z repeats after ground_period.
    assert math.sqrt(np.sum(a**2) / 2) == pytest.approx(2e-5, rel=1e-12)
    assert disk_kernel.ground_height(params, 12.3 + p.ground_period) == pytest.approx(
        disk_kernel.ground_height(params, 12.3), abs=1e-15)
    wavelengths = 2 * math.pi / k
    assert wavelengths.min() >= p.ground_wavelength_min - 1e-12 and wavelengths.max() <= p.ground_wavelength_max + 1e-12
    assert not np.allclose(DiskParameters(ground_irregularity=2e-5, ground_seed=8).ground_harmonics_table()[2], phi)


def test_ideal_track_has_no_ground_terms():
    assert DiskParameters().to_array().size == disk_kernel.N_PARAMS


def _lateral_solution(damping, t_end=2.0, amplitude=0.004):
    model = DiskModel(DiskParameters(lateral=True, lateral_damping=damping, initial_lateral=amplitude))
    surface = PeriodicSplineSurface(np.full(64, 0.5))
    y = solve(model, surface, model.initial_state(surface), t_end, InnerSettings(rtol=1e-11, atol=1e-11))
    return y[3], y[7]


def test_undamped_lateral_motion_is_the_harmonic_oscillator_of_eq_24():
    q4, dq4 = _lateral_solution(0.0)
    omega = math.sqrt(4147.0 / 300.0)
    # q4 is decoupled from the rolling motion: exact solution A cos(omega t); rtol 1e-11.
    assert q4 == pytest.approx(0.004 * math.cos(omega * 2.0), abs=1e-11)
    assert dq4 == pytest.approx(-0.004 * omega * math.sin(omega * 2.0), abs=1e-10)


def test_damped_lateral_motion_decays_as_eq_25():
    q4, _ = _lateral_solution(514.0)
    zeta_omega = 514.0 / (2 * 300.0)
    omega_d = math.sqrt(4147.0 / 300.0 - zeta_omega**2)
    exact = 0.004 * math.exp(-zeta_omega * 2.0) * (math.cos(omega_d * 2.0) + zeta_omega / omega_d * math.sin(omega_d * 2.0))
    assert q4 == pytest.approx(exact, abs=1e-11)


def test_impulses_have_the_requested_statistics_and_are_reproducible():
    std, interval, duration = 3000.0, 0.1, 1e-3
    times = (np.arange(20000) + 0.5) * interval
    heights = np.array([disk_kernel.impulse_force(t - 0.5 * interval + 0.5 * duration, std, interval, duration, 3)
                        for t in times])
    # 20000 draws of N(0, std^2): the mean is within 4 standard errors, the std within 3 %.
    assert abs(heights.mean()) < 4 * std / math.sqrt(heights.size)
    assert heights.std() == pytest.approx(std, rel=0.03)
    between = [disk_kernel.impulse_force(t, std, interval, duration, 3) for t in times]
    assert np.all(np.array(between) == 0.0)  # no force between pulses
    again = disk_kernel.impulse_force(0.5 * duration, std, interval, duration, 3)
    assert again == heights[0]
    assert disk_kernel.impulse_force(0.5 * duration, std, interval, duration, 4) != again


def test_tread_collection_with_a_fixed_contact_spreads_power_over_the_patch():
    model = DiskModel(DiskParameters(lateral=True))  # q4 = 0 and no forcing: the contact stays at y = 0
    surface = TreadSurface(np.full((9, 128), 0.5), lateral_min=-0.02, lateral_spacing=0.005, patch_width=0.01)
    result = WearCollector(model, InnerSettings(), CollectionSettings(warmup=0.0, min_window=1.0, max_window=1.0)).collect(
        surface, DynamicState(model.initial_state(surface)))
    rows = result.mean_power_density.mean(axis=1)
    power = result.mean_power
    # A 10 mm patch centred on node y = 0 (cell 5 mm wide) covers that cell and half of
    # each neighbour: P_bar = P, P/2, P/2 there and 0 elsewhere (rtol: integrator 1e-7).
    np.testing.assert_allclose(rows, [0, 0, 0, power / 2, power, power / 2, 0, 0, 0], rtol=1e-7, atol=1e-12)


def test_tread_collection_conserves_energy_with_lateral_motion():
    model = DiskModel(DiskParameters(lateral=True, initial_lateral=0.008))
    surface = TreadSurface(np.full((9, 128), 0.5), lateral_min=-0.02, lateral_spacing=0.005, patch_width=0.01)
    result = WearCollector(model, InnerSettings(), CollectionSettings(warmup=0.0, min_window=2.0, max_window=2.0)).collect(
        surface, DynamicState(model.initial_state(surface)))
    density = result.mean_power_density
    # sum_j P_bar_j dy / w, averaged over the angle, is the mean power: nothing lost.
    assert np.sum(density.mean(axis=1)) * 0.005 / 0.01 == pytest.approx(result.mean_power, rel=1e-12)
    assert np.count_nonzero(density.mean(axis=1) > 0.01 * result.mean_power) >= 4  # it moved across the tread


def test_impulse_pulses_must_fit_their_interval():
    with pytest.raises(ValidationError, match="impulse_duration"):
        DiskParameters(impulse_interval=0.01, impulse_duration=0.02)
