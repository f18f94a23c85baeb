"""Mapping the energy dissipated in one integrator step onto the surface grid (eq. 22-23).

Within a step the dissipated energy is represented as a function of the contact angle,
W(tau), by the cubic Hermite interpolant of its end values (0 and the step's energy E)
and end slopes dW/dtau = P / (dtau/dt) (the step's dense output, O(h^4) like the
interpolant in time). The energy between consecutive bin boundaries goes to the bin the
contact was in. Bins are centred on the surface nodes: bin i covers
[tau_i - d/2, tau_i + d/2), d = 2 pi / n. Working in tau directly needs no root finding
per boundary, which halves the cost of an inner step.

These are numba kernels because they run once per accepted inner step.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

TWO_PI = 2.0 * math.pi


@njit(cache=True, inline="always")
def hermite(theta, p0, m0, p1, m1):
    """Cubic Hermite interpolant on theta in [0, 1]; m0, m1 are slopes times the step."""
    t2 = theta * theta
    t3 = t2 * theta
    return (2 * t3 - 3 * t2 + 1) * p0 + (t3 - 2 * t2 + theta) * m0 + (-2 * t3 + 3 * t2) * p1 + (t3 - t2) * m1


@njit(cache=True, inline="always")
def hermite_slope(theta, p0, m0, p1, m1):
    t2 = theta * theta
    return (6 * t2 - 6 * theta) * p0 + (3 * t2 - 4 * theta + 1) * m0 + (-6 * t2 + 6 * theta) * p1 + (3 * t2 - 2 * theta) * m1


@njit(cache=True)
def crossing_fraction(target, p0, m0, p1, m1):
    """theta in [0, 1] where the Hermite interpolant reaches ``target`` (monotone case)."""
    span = p1 - p0
    theta = (target - p0) / span if span != 0.0 else 0.5
    for _ in range(8):
        value = hermite(theta, p0, m0, p1, m1) - target
        slope = hermite_slope(theta, p0, m0, p1, m1)
        if slope <= 0.0:
            break
        step = value / slope
        theta -= step
        if theta < 0.0:
            theta = 0.0
        elif theta > 1.0:
            theta = 1.0
        if abs(step) < 1e-15:
            break
    return theta


@njit(cache=True)
def bin_index(angle, n_bins):
    """Index of the node-centred bin holding surface angle ``angle`` [rad]."""
    spacing = TWO_PI / n_bins
    index = int(math.floor(angle / spacing + 0.5)) % n_bins
    return index


@njit(cache=True)
def bin_step_energy(energy_bins, angle0, angle_rate0, angle1, angle_rate1, energy, power0, power1):
    """Add the energy of one step [J] to the bins it passed (eq. 22-23).

    angle0/1 [rad] and angle_rate0/1 [rad/s] at the step's ends, energy [J] dissipated
    in the step, power0/1 [W] at its ends (the map is in the angle: no step length needed).
    """
    n_bins = energy_bins.shape[0]
    spacing = TWO_PI / n_bins
    first = bin_index(angle0, n_bins)
    lower = math.floor(angle0 / spacing + 0.5)
    upper = math.floor(angle1 / spacing + 0.5)
    crossings = int(upper - lower)
    if crossings == 0:
        energy_bins[first] += energy
        return
    span = angle1 - angle0
    if crossings < 0 or angle_rate0 <= 0.0 or angle_rate1 <= 0.0 or span <= 0.0:
        # Contact not moving forward: no monotone map; give the energy to the end bin.
        energy_bins[bin_index(angle1, n_bins)] += energy
        return
    # Slopes of W over the unit interval theta = (tau - angle0) / span.
    slope0 = power0 / angle_rate0 * span
    slope1 = power1 / angle_rate1 * span
    inverse_span = 1.0 / span
    energy_prev = 0.0
    index = first
    for k in range(1, crossings + 1):
        theta = ((lower + k - 0.5) * spacing - angle0) * inverse_span
        energy_here = hermite(theta, 0.0, slope0, energy, slope1)
        energy_bins[index] += energy_here - energy_prev
        energy_prev = energy_here
        index += 1
        if index == n_bins:
            index = 0
    energy_bins[index] += energy - energy_prev


@njit(cache=True)
def bin_step_energy_tread(energy_bins, surface_coefficients, angle0, angle_rate0, angle1, angle_rate1, energy,
                          power0, power1, lateral0, lateral1):
    """The 2-D map for a tread surface r(tau, y) (paper Fig. 12, 15).

    ``energy_bins`` is flat, row j (lateral node y_j) holding the angle bins. The step's
    energy is spread over a patch of width w (from the surface header) centred on the
    mean lateral contact position; each lateral cell [y_j - dy/2, y_j + dy/2) gets its
    overlap share (the edge cells also take what falls beyond the grid), and within a
    row the angular map of :func:`bin_step_energy` applies.
    """
    n = int(surface_coefficients[0])
    n_lateral = int(surface_coefficients[1])
    lateral_min = surface_coefficients[2]
    spacing = surface_coefficients[3]
    width = surface_coefficients[4]
    centre = 0.5 * (lateral0 + lateral1)
    low = centre - 0.5 * width
    high = centre + 0.5 * width
    for j in range(n_lateral):
        cell_low = lateral_min + (j - 0.5) * spacing if j > 0 else -math.inf
        cell_high = lateral_min + (j + 0.5) * spacing if j < n_lateral - 1 else math.inf
        overlap = min(high, cell_high) - max(low, cell_low)
        if overlap <= 0.0:
            continue
        share = overlap / width
        bin_step_energy(energy_bins[j * n : (j + 1) * n], angle0, angle_rate0, angle1, angle_rate1,
                        share * energy, share * power0, share * power1)


def bin_step_energy_reference(n_bins, angle_of, power_of, t0, t1, samples=200_000):
    """Slow reference: quadrature of P(t) over fine sub-intervals, binned by angle.

    angle_of, power_of: callables of time [s]; returns energy per bin [J].
    """
    times = np.linspace(t0, t1, samples + 1)
    mid = 0.5 * (times[1:] + times[:-1])
    dt = np.diff(times)
    spacing = TWO_PI / n_bins
    indices = np.floor(np.asarray(angle_of(mid)) / spacing + 0.5).astype(np.int64) % n_bins
    return np.bincount(indices, weights=np.asarray(power_of(mid)) * dt, minlength=n_bins)
