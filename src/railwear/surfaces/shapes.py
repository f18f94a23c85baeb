"""Initial wheel shapes as nodal radii (pure functions, SI units)."""

from __future__ import annotations

import math

import numpy as np


def centred_cubic_bspline(x):
    """Centred cubic B-spline scaled to B(0) = 1, support |x| < 1 (disk-benchmark spec)."""
    x = np.abs(np.asarray(x, dtype=np.float64))
    two_x = 2.0 * x
    inner = (2.0 / 3.0 - two_x**2 + two_x**3 / 2.0) / (2.0 / 3.0)
    outer = ((2.0 - two_x) ** 3 / 6.0) / (2.0 / 3.0)
    return np.where(x < 0.5, inner, np.where(x < 1.0, outer, 0.0))


def trough_radius(tau, nominal_radius=0.5, depth=75e-6, half_width=0.2, centre=math.pi):
    """r0(tau) = R0 - h B((tau - centre) / w) [m]: the benchmark's single trough.

    tau [rad], nominal_radius R0 [m], depth h [m], half_width w [rad], centre [rad].
    The angle difference is wrapped to (-pi, pi] so a trough may straddle tau = 0.
    """
    tau = np.asarray(tau, dtype=np.float64)
    offset = (tau - centre + math.pi) % (2.0 * math.pi) - math.pi
    return nominal_radius - depth * centred_cubic_bspline(offset / half_width)


def harmonic_radius(tau, nominal_radius=0.5, amplitude=1e-6, order=1, phase=0.0):
    """r0(tau) = R0 + eps cos(n tau + phase) [m]: a small harmonic out-of-roundness."""
    tau = np.asarray(tau, dtype=np.float64)
    return nominal_radius + amplitude * np.cos(order * tau + phase)
