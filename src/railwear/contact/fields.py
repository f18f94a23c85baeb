"""Local fields over the contact patch: pressure, traction, slip velocity, frictional power.

A :class:`TractionField` lives on FASTSIM's strip grid: ``ny`` strips of equal width ``dy``
across the ellipse (lateral coordinate y, centres ``y[j]``), each split into ``nx`` cells of
length ``dx[j] = 2 A(y_j)/nx`` along the rolling direction, ``A(y) = a sqrt(1 - y^2/b^2)``.
Cell centres run from the leading edge (x = +A) to the trailing edge (x = -A): the patch moves in
+x over the surfaces. Arrays are (ny, nx). Tractions act on body 1 (the wheel); the slip velocity
is that of body 1 relative to body 2, so frictional power density = -traction . slip >= 0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from railwear.contact.errors import ContactInputError, require_positive

__all__ = ["TractionField", "strip_grid", "uniform_slip_field"]


@dataclass(frozen=True)
class TractionField:
    """Fields over the patch on the strip grid (SI units; see module docstring).

    x: (ny, nx) cell-centre rolling coordinate [m]; y: (ny,) strip centres [m]; dx: (ny,) cell
    lengths [m]; dy: strip width [m]; pressure, traction_x, traction_y: [Pa];
    slip_velocity_x, slip_velocity_y: [m/s]; power_density: [W/m^2]; sliding: (ny, nx) bool,
    True in the slip area; speed: rolling speed [m/s]; a, b: semi-axes [m].
    """

    x: np.ndarray
    y: np.ndarray
    dx: np.ndarray
    dy: float
    pressure: np.ndarray
    traction_x: np.ndarray
    traction_y: np.ndarray
    slip_velocity_x: np.ndarray
    slip_velocity_y: np.ndarray
    power_density: np.ndarray
    sliding: np.ndarray
    speed: float
    a: float
    b: float

    @property
    def cell_area(self) -> np.ndarray:
        """(ny, 1) cell areas dx_j dy [m^2], broadcastable against the fields."""
        return (self.dx * self.dy)[:, None]

    @property
    def total_power(self) -> float:
        """Frictional power summed over the patch [W]."""
        return float(np.sum(self.power_density * self.cell_area))

    def strip_energy_per_length(self) -> np.ndarray:
        """(ny,) energy dissipated per unit rolled distance per unit width [J/m^2 = N/m].

        sum over x of power_density dx / speed: what one passage deposits at lateral position y.
        """
        return np.sum(self.power_density, axis=1) * self.dx / self.speed


def strip_grid(a: float, b: float, nx: int, ny: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """Cell centres (x (ny, nx), y (ny,)), cell lengths dx (ny,) and strip width dy of the grid."""
    dy = 2.0 * b / ny
    y = -b + dy * (np.arange(ny) + 0.5)
    half_length = a * np.sqrt(np.maximum(1.0 - (y / b) ** 2, 0.0))
    dx = 2.0 * half_length / nx
    x = half_length[:, None] - dx[:, None] * (np.arange(nx)[None, :] + 0.5)
    return x, y, dx, dy


def uniform_slip_field(
    a: float,
    b: float,
    normal_force: float,
    fx: float,
    fy: float,
    power: float,
    speed: float,
    nx: int = 30,
    ny: int = 30,
) -> TractionField:
    """Surrogate field for closed-form creep laws, which give totals but no local distribution.

    Assumes the Hertzian pressure, a traction proportional to it, t = (Fx, Fy) p / N, and one
    uniform slip velocity v opposite to the traction with |v| = power / |F|, so that the
    field's forces and summed power equal the given totals. The dissipated energy then spreads
    over the width like the strip load, i.e. proportional to 1 - (y/b)^2.
    """
    where = "uniform_slip_field"
    a = require_positive(a, "a", where)
    b = require_positive(b, "b", where)
    normal_force = require_positive(normal_force, "normal_force", where)
    speed = require_positive(speed, "speed", where)
    if power < 0.0 or not math.isfinite(power):
        raise ContactInputError(f"{where}: power must be finite and >= 0, got {power!r}")
    x, y, dx, dy = strip_grid(a, b, nx, ny)
    shape = np.sqrt(np.maximum(1.0 - (x / a) ** 2 - (y[:, None] / b) ** 2, 0.0))
    area = (dx * dy)[:, None]
    pressure = shape * (normal_force / np.sum(shape * area))
    traction_x = pressure * (fx / normal_force)
    traction_y = pressure * (fy / normal_force)
    force = math.hypot(fx, fy)
    if force > 0.0 and power > 0.0:
        slip = power / force
        vx = np.full_like(x, -slip * fx / force)
        vy = np.full_like(x, -slip * fy / force)
    else:
        vx = np.zeros_like(x)
        vy = np.zeros_like(x)
    power_density = -(traction_x * vx + traction_y * vy)
    return TractionField(
        x=x, y=y, dx=dx, dy=dy, pressure=pressure, traction_x=traction_x, traction_y=traction_y,
        slip_velocity_x=vx, slip_velocity_y=vy, power_density=power_density,
        sliding=power_density > 0.0, speed=speed, a=a, b=b,
    )
