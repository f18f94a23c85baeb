"""Right-hand side of the disk-wheel benchmark (paper eq. 8-14, spec disk-benchmark.md)."""

from __future__ import annotations

import math

from numba import njit

from railwear.models.base import (
    AUX_CONTACT_ANGLE,
    AUX_CONTACT_ANGLE_RATE,
    AUX_NORMAL_FORCE,
    AUX_POWER,
)
from railwear.surfaces.kernels import surface_radius

# Parameter array layout (see DiskParameters.to_array).
P_K, P_D, P_MU, P_M, P_J, P_C, P_FG, P_G, P_MOMENT, P_FROZEN = range(10)
N_PARAMS = 10


@njit(cache=True, inline="always")
def disk_rhs(t, y, params, surface_kind, surface_coefficients, dydt, aux):
    """dy/dt of y = (q1, q2, q3, dq1, dq2, dq3) and the contact outputs (aux)."""
    # All inputs are read into locals before any output is written: numba must assume
    # the arrays may alias, and interleaved loads and stores cost a factor of three.
    stiffness = params[P_K]
    damping = params[P_D]
    friction_slope = params[P_MU]
    mass = params[P_M]
    inertia = params[P_J]
    drag = params[P_C]
    weight_and_load = params[P_FG] + mass * params[P_G]
    moment = params[P_MOMENT]
    frozen = params[P_FROZEN] != 0.0
    height = y[1]
    speed = y[3]
    vertical_speed = y[4]
    spin = y[5]
    tau = -y[2]  # eq. 11: the surface angle in contact
    radius = surface_radius(surface_kind, surface_coefficients, tau)
    penetration = radius - height
    if penetration > 0.0:
        normal_force = stiffness * penetration * math.sqrt(penetration) - damping * vertical_speed  # eq. 13
    else:
        normal_force = 0.0
    # Frozen variant: friction sees the static load, not the dynamic normal force (Fig. 11).
    friction_normal = -weight_and_load if frozen else normal_force
    slip = speed + spin * radius  # eq. 12
    friction = -friction_slope * friction_normal * slip  # eq. 14
    inverse_mass = 1.0 / mass
    acceleration = (friction - drag * abs(speed) * speed) * inverse_mass  # eq. 8
    vertical_acceleration = (weight_and_load + normal_force) * inverse_mass  # eq. 9
    angular_acceleration = (moment + radius * friction) / inertia  # eq. 10
    dydt[0] = speed
    dydt[1] = vertical_speed
    dydt[2] = spin
    dydt[3] = acceleration
    dydt[4] = vertical_acceleration
    dydt[5] = angular_acceleration
    aux[AUX_POWER] = -slip * friction
    aux[AUX_NORMAL_FORCE] = friction_normal
    aux[AUX_CONTACT_ANGLE] = tau
    aux[AUX_CONTACT_ANGLE_RATE] = -spin
