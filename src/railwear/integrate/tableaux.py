"""Butcher tableaux of the inner integrators (explicit Runge-Kutta).

Each tableau is a plain tuple of arrays so the compiled integrator stays generic:
``a`` (s x s, strictly lower), ``b`` (s), ``c`` (s), ``e`` (s, error weights b - b_hat),
``error_order`` (order of the error estimate, for the step-size exponent), ``fsal``
(the last stage is f at the new point) and ``adaptive``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Tableau:
    name: str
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
    """Dormand & Prince (1980) 5(4), FSAL, 7 stages; 5th-order solution propagated."""
    a = np.zeros((7, 7))
    a[1, 0] = 1 / 5
    a[2, :2] = [3 / 40, 9 / 40]
    a[3, :3] = [44 / 45, -56 / 15, 32 / 9]
    a[4, :4] = [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729]
    a[5, :5] = [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656]
    a[6, :6] = [35 / 384, 0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84]
    b = a[6].copy()
    b_hat = np.array([5179 / 57600, 0, 7571 / 16695, 393 / 640, -92097 / 339200, 187 / 2100, 1 / 40])
    c = np.array([0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1, 1])
    return Tableau("dopri5", a, b, c, b - b_hat, order=5, error_order=4, fsal=True, adaptive=True)


def _classical_rk4() -> Tableau:
    a = np.zeros((4, 4))
    a[1, 0] = 0.5
    a[2, 1] = 0.5
    a[3, 2] = 1.0
    b = np.array([1 / 6, 1 / 3, 1 / 3, 1 / 6])
    c = np.array([0, 0.5, 0.5, 1.0])
    return Tableau("rk4", a, b, c, np.zeros(4), order=4, error_order=4, fsal=False, adaptive=False)


TABLEAUX = {"dopri5": _dormand_prince_54(), "rk4": _classical_rk4()}


def get_tableau(method: str) -> Tableau:
    try:
        return TABLEAUX[method]
    except KeyError:
        raise ValueError(f"unknown inner method {method!r}; allowed: {', '.join(TABLEAUX)}") from None
