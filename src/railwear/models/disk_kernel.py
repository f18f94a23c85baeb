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
    k = params[P_K]
    m = params[P_M]
    weight_and_load = params[P_FG] + m * params[P_G]
    tau = -y[2]  # eq. 11: the surface angle in contact
    radius = surface_radius(surface_kind, surface_coefficients, tau)
    penetration = radius - y[1]
    if penetration > 0.0:
        normal_force = k * penetration * math.sqrt(penetration) - params[P_D] * y[4]  # eq. 13
    else:
        normal_force = 0.0
    # Frozen variant: friction sees the static load, not the dynamic normal force (Fig. 11).
    friction_normal = -weight_and_load if params[P_FROZEN] != 0.0 else normal_force
    slip = y[3] + y[5] * radius  # eq. 12
    friction = -params[P_MU] * friction_normal * slip  # eq. 14
    dydt[0] = y[3]
    dydt[1] = y[4]
    dydt[2] = y[5]
    dydt[3] = (friction - params[P_C] * abs(y[3]) * y[3]) / m  # eq. 8
    dydt[4] = (weight_and_load + normal_force) / m  # eq. 9
    dydt[5] = (params[P_MOMENT] + radius * friction) / params[P_J]  # eq. 10
    aux[AUX_POWER] = -slip * friction
    aux[AUX_NORMAL_FORCE] = friction_normal if params[P_FROZEN] != 0.0 else normal_force
    aux[AUX_CONTACT_ANGLE] = tau
    aux[AUX_CONTACT_ANGLE_RATE] = -y[5]
