"""Compiled model dispatcher: one switch over ``model_id`` for every integrator kernel.

Integrators call :func:`evaluate`; adding a model means adding one branch here. A switch
(instead of passing jitted functions around) keeps numba's on-disk cache valid across
processes, which the whole-benchmark time target depends on. The integrator calls it
from one call site in its stage loop, so the models are compiled into it once (inlining
it into eleven written-out stages made LLVM's compile time explode).
"""

from __future__ import annotations

import math

from numba import njit

from railwear.models.disk_kernel import disk_rhs

DISK = 0


@njit(cache=True, inline="always")
def evaluate(model_id, t, y, params, surface_kind, surface_coefficients, dydt, aux):
    """Write dy/dt into ``dydt`` and the contact outputs into ``aux`` for model ``model_id``."""
    if model_id == DISK:
        disk_rhs(t, y, params, surface_kind, surface_coefficients, dydt, aux)
    else:
        # No exception in the hot path: a NaN derivative makes the integrator stop NOT_FINITE.
        for i in range(dydt.shape[0]):
            dydt[i] = math.nan
