"""Butcher tableaux of the inner integrators (explicit Runge-Kutta).

The coefficients are module-level floats so the compiled kernel reads them as
compile-time constants (a specialised stage routine is about three times faster than a
generic loop over tableau arrays); :class:`Tableau` assembles the same numbers as arrays
for tests and documentation, so they are written down once.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# Dormand & Prince (1980) 5(4), FSAL, 7 stages; the 5th-order solution is propagated.
DP_C2, DP_C3, DP_C4, DP_C5 = 1 / 5, 3 / 10, 4 / 5, 8 / 9
DP_A21 = 1 / 5
DP_A31, DP_A32 = 3 / 40, 9 / 40
DP_A41, DP_A42, DP_A43 = 44 / 45, -56 / 15, 32 / 9
DP_A51, DP_A52, DP_A53, DP_A54 = 19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729
DP_A61, DP_A62, DP_A63, DP_A64, DP_A65 = 9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656
DP_B1, DP_B3, DP_B4, DP_B5, DP_B6 = 35 / 384, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84
# Embedded 4th-order weights b_hat; the error weights are E = b - b_hat.
DP_BH1, DP_BH3, DP_BH4, DP_BH5, DP_BH6, DP_BH7 = (
    5179 / 57600, 7571 / 16695, 393 / 640, -92097 / 339200, 187 / 2100, 1 / 40)
DP_E1 = DP_B1 - DP_BH1
DP_E3 = DP_B3 - DP_BH3
DP_E4 = DP_B4 - DP_BH4
DP_E5 = DP_B5 - DP_BH5
DP_E6 = DP_B6 - DP_BH6
DP_E7 = -DP_BH7

METHOD_DOPRI5 = 0
METHOD_RK4 = 1


@dataclass(frozen=True)
class Tableau:
    name: str
    code: int
    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    e: np.ndarray
    order: int
    error_order: int
    fsal: bool
    adaptive: bool

    @property
    def stages(self) -> int:
        return self.b.shape[0]


def _dormand_prince_54() -> Tableau:
    a = np.zeros((7, 7))
    a[1, 0] = DP_A21
    a[2, :2] = [DP_A31, DP_A32]
    a[3, :3] = [DP_A41, DP_A42, DP_A43]
    a[4, :4] = [DP_A51, DP_A52, DP_A53, DP_A54]
    a[5, :5] = [DP_A61, DP_A62, DP_A63, DP_A64, DP_A65]
    a[6, :6] = [DP_B1, 0, DP_B3, DP_B4, DP_B5, DP_B6]
    b = a[6].copy()
    e = np.array([DP_E1, 0, DP_E3, DP_E4, DP_E5, DP_E6, DP_E7])
    c = np.array([0, DP_C2, DP_C3, DP_C4, DP_C5, 1, 1])
    return Tableau("dopri5", METHOD_DOPRI5, a, b, c, e, order=5, error_order=4, fsal=True, adaptive=True)


def _classical_rk4() -> Tableau:
    a = np.zeros((4, 4))
    a[1, 0] = 0.5
    a[2, 1] = 0.5
    a[3, 2] = 1.0
    b = np.array([1 / 6, 1 / 3, 1 / 3, 1 / 6])
    c = np.array([0, 0.5, 0.5, 1.0])
    return Tableau("rk4", METHOD_RK4, a, b, c, np.zeros(4), order=4, error_order=4, fsal=False, adaptive=False)


TABLEAUX = {"dopri5": _dormand_prince_54(), "rk4": _classical_rk4()}


def get_tableau(method: str) -> Tableau:
    try:
        return TABLEAUX[method]
    except KeyError:
        raise ValueError(f"unknown inner method {method!r}; allowed: {', '.join(TABLEAUX)}") from None
