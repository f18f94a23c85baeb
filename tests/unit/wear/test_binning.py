"""Energy of one step mapped to node-centred bins (eq. 22-23)."""

import math

import numpy as np
import pytest

from railwear.wear.binning import bin_index, bin_step_energy, bin_step_energy_reference

N = 64
SPACING = 2 * math.pi / N


def test_a_step_inside_one_bin_lands_there():
    bins = np.zeros(N)
    centre = 10 * SPACING  # node 10
    bin_step_energy(bins, centre - 0.2 * SPACING, 60.0, centre + 0.3 * SPACING, 60.0, 2.5, 1.0, 1.0)
    assert bins[10] == 2.5 and bins.sum() == 2.5


def test_an_impulse_at_a_known_angle_lands_in_the_right_bin():
    # Power concentrated near angle 1.0 rad: the bin holding 1.0 rad gets it all.
    bins = np.zeros(N)
    impulse_angle = 1.0
    expected = bin_index(impulse_angle, N)
    assert expected == round(1.0 / SPACING) % N
    # A short step (1/10 of a bin) around the impulse.
    bin_step_energy(bins, impulse_angle - 0.05 * SPACING, 60.0, impulse_angle + 0.05 * SPACING, 60.0, 7.0, 0.0, 0.0)
    assert np.flatnonzero(bins).tolist() == [expected]
    assert bins[expected] == pytest.approx(7.0, rel=1e-15)


def test_uniform_power_over_whole_revolutions_gives_uniform_density():
    bins = np.zeros(N)
    rate, power, h = 60.0, 19.1, 1.3e-4  # rad/s, W, s; h is not commensurate with the bins
    angle, total_time = 0.0123, 0.0
    target = 0.0123 + 2 * math.pi * 5
    while angle < target:
        step = min(h, (target - angle) / rate)
        bin_step_energy(bins, angle, rate, angle + rate * step, rate, power * step, power, power)
        angle += rate * step
        total_time += step
    density = N * bins / total_time  # P_bar = 2 pi E / (d T_sim)
    # Constant rate and power: the Hermite map is exact, so P_bar = P to rounding.
    np.testing.assert_allclose(density, power, rtol=1e-9)


def _curved_step_error(h):
    """Max error [J] of the binned split of one curved step against the exact split."""
    # Start so that a bin boundary is crossed a quarter into the step for every h: the
    # split error then scales with h alone.
    a_rate, a_acc = 60.0, 4000.0  # rad/s, rad/s^2 (strong acceleration)
    a0 = 4.5 * SPACING - 0.25 * a_rate * h
    p0, p_slope = 20.0, 3000.0  # W, W/s

    def angle(t):
        return a0 + a_rate * t + 0.5 * a_acc * t**2

    def work(t):
        return p0 * t + 0.5 * p_slope * t**2

    bins = np.zeros(N)
    bin_step_energy(bins, angle(0), a_rate, angle(h), a_rate + a_acc * h, work(h), p0, p0 + p_slope * h)
    exact = np.zeros(N)
    times = [0.0]
    first, last = math.floor(angle(0) / SPACING + 0.5), math.floor(angle(h) / SPACING + 0.5)
    for k in range(first, last):
        c = a0 - (k + 0.5) * SPACING  # crossing: 0.5 a_acc t^2 + a_rate t + c = 0
        times.append((-a_rate + math.sqrt(a_rate**2 - 2 * a_acc * c)) / a_acc)
    times.append(h)
    for index, (t0, t1) in enumerate(zip(times[:-1], times[1:])):
        exact[(first + index) % N] += work(t1) - work(t0)
    assert np.count_nonzero(exact) >= 2  # the step really crosses boundaries
    assert bins.sum() == pytest.approx(work(h), rel=1e-13)  # energy is conserved exactly
    return np.max(np.abs(bins - exact)), work(h)


def test_energy_split_on_a_curved_trajectory_converges_at_fourth_order():
    # W(tau) is interpolated by a cubic Hermite in the angle: the split error of one step
    # is O(h^4) of its energy (the dense output's order), so halving h gains ~16x.
    results = [_curved_step_error(h) for h in (2e-3, 1e-3, 5e-4)]
    errors = np.array([error for error, _ in results])
    error_1ms, energy_1ms = results[1]
    assert error_1ms < 1e-5 * energy_1ms  # a 1 ms step (the benchmark's) with 7 % rate change
    ratios = errors[:-1] / errors[1:]
    assert np.all(ratios > 12), (errors, ratios)  # observed order > 3.6


def test_slow_reference_quadrature_agrees():
    # The slow, obvious reference (fine midpoint quadrature) on a constant-rate step.
    h = 1e-3
    bins = np.zeros(N)
    bin_step_energy(bins, 0.2, 60.0, 0.2 + 60.0 * h, 60.0, 19.0 * h, 19.0, 19.0)
    reference = bin_step_energy_reference(N, lambda t: 0.2 + 60.0 * t, lambda t: 19.0 + 0 * t, 0.0, h)
    # Midpoint samples of 5e-9 s misplace at most half a sample (5e-8 J) per boundary.
    np.testing.assert_allclose(bins, reference, atol=1e-7)


def test_wrap_around_two_pi():
    bins = np.zeros(N)
    start = 2 * math.pi - 0.3 * SPACING
    h = SPACING / 60.0
    bin_step_energy(bins, start, 60.0, start + SPACING, 60.0, 1.0, 1.0 / h, 1.0 / h)
    # From -0.3 d to +0.7 d around node 0 at constant rate and power: bin 0 spans
    # [-d/2, d/2), so it gets 0.8 of the energy and bin 1 the remaining 0.2.
    assert bins[0] == pytest.approx(0.8, rel=1e-12)
    assert bins[1] == pytest.approx(0.2, rel=1e-12)
