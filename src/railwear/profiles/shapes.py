"""Analytic test shapes with exact contact answers: a conical wheel and circular profiles."""

from __future__ import annotations

import numpy as np

from .profile import Profile, ProfileError


def conical_wheel(tan_gamma: float, u_min: float = -0.045, u_max: float = 0.05, n: int = 96) -> Profile:
    """Cone without flange: radius increase z = -u tan(gamma) [m] (radius falls to the field
    side), profile origin on the taping line 70 mm from the flange back."""
    if not (np.isfinite(tan_gamma) and 0.0 < tan_gamma < 1.0):
        raise ProfileError(f"conical_wheel: tan_gamma must be in (0, 1), got {tan_gamma!r}")
    u = np.linspace(u_min, u_max, n)
    return Profile(u, -u * tan_gamma, kind="wheel", name=f"cone {tan_gamma:g}", flange_back_y=-0.070)


def circular_rail(radius: float, half_width: float = 0.05, n: int = 1001) -> Profile:
    """Rail head as one circular arc of ``radius`` [m], top at the origin (z downward)."""
    if not (np.isfinite(radius) and radius > half_width > 0):
        raise ProfileError(f"circular_rail: need radius > half_width > 0, got {radius!r}, {half_width!r}")
    v = np.linspace(-half_width, half_width, n)
    return Profile(v, radius - np.sqrt(radius**2 - v**2), kind="rail", name=f"circle R{radius * 1e3:g}")


def circular_wheel(radius: float, half_width: float = 0.05, n: int = 1001) -> Profile:
    """Wheel profile as one convex circular arc of ``radius`` [m], lowest point at the origin."""
    if not (np.isfinite(radius) and radius > half_width > 0):
        raise ProfileError(f"circular_wheel: need radius > half_width > 0, got {radius!r}, {half_width!r}")
    u = np.linspace(-half_width, half_width, n)
    return Profile(u, np.sqrt(radius**2 - u**2) - radius, kind="wheel", name=f"circle R{radius * 1e3:g}",
                   flange_back_y=-0.070)
