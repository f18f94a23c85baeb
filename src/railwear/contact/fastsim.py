"""FASTSIM: Kalker's simplified theory of rolling contact (Kalker 1982, Veh. Syst. Dyn. 11).

Simplified theory: the surface displacement is u = L t (t the traction on body 1, L a
flexibility [m/Pa]). Rolling steadily, a particle entering the patch at the leading edge
x = +A(y) carries no traction; marching towards the trailing edge by a step h the traction that
would keep it in adhesion is ``t_trial = t_prev - h w / L`` with the rigid slip
``w = (xi - phi y, eta + phi x)`` taken at the middle of the step. If ``|t_trial| <= mu p`` the particle sticks (``t = t_trial``),
otherwise it slips with ``t = mu p t_trial / |t_trial|`` (traction bound) and the slip
velocity is ``v = V (L/h) (t - t_trial)``; frictional power density ``-t . v >= 0``.

Flexibility. From Kalker's creepage coefficients (:mod:`railwear.contact.kalker`)::

    L1 = 8a/(3 C11 G),  L2 = 8a/(3 C22 G),  L3 = pi a sqrt(a/b)/(4 C23 G)
    L  = (|xi| L1 + |eta| L2 + c |phi| L3) / sqrt(xi^2 + eta^2 + c^2 phi^2),   c = sqrt(ab)

(Kalker's weighted single flexibility), so that FASTSIM reproduces Kalker's linear theory for
pure longitudinal, pure lateral and pure spin creepage at small creepage.

Traction bound (``elliptical``):

- elliptical (default, advised): Hertz pressure p = 3N/(2 pi a b) sqrt(1 - x^2/a^2 - y^2/b^2).
  The bound's infinite slope at the leading edge keeps an adhesion zone there at every finite
  creepage, so |F| approaches mu N only asymptotically.
- parabolic: Kalker's original p = 2N/(pi a b) (1 - x^2/a^2 - y^2/b^2). Slip starts earlier at
  the trailing edge and the whole patch slides at a finite creepage; for pure xi this happens at
  ``|xi| >= 32 mu N / (3 pi a b C11 G)``, beyond which |Fx| = mu N exactly.

Both bounds have the same linear slope (the adhesion solution does not depend on the pressure).
On the grid the pressure is scaled so that its cell sum is exactly N, so full sliding gives
exactly mu N. Grid: see :mod:`railwear.contact.fields` (ny strips, nx cells per strip; the
first step from the leading edge is half a cell, then whole cells, so the linear adhesion
traction is integrated exactly by the midpoint sum).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from railwear.contact.errors import ContactInputError, require_finite, require_poisson, require_positive
from railwear.contact.fields import TractionField, strip_grid
from railwear.contact.kalker import kalker_coefficients_kernel

__all__ = [
    "FastsimResult",
    "fastsim",
    "fastsim_flexibility_kernel",
    "fastsim_forces_kernel",
    "fastsim_kernel",
    "fastsim_numpy",
]

BOUNDS = ("elliptical", "parabolic")


@njit(cache=True)
def fastsim_flexibility_kernel(
    xi: float, eta: float, phi: float, a: float, b: float, shear_modulus: float, poisson: float
) -> float:
    """Kalker's weighted flexibility L [m/Pa] (module docstring)."""
    c11, c22, c23 = kalker_coefficients_kernel(a / b, poisson)
    l1 = 8.0 * a / (3.0 * c11 * shear_modulus)
    l2 = 8.0 * a / (3.0 * c22 * shear_modulus)
    l3 = math.pi * a * math.sqrt(a / b) / (4.0 * c23 * shear_modulus)
    c = math.sqrt(a * b)
    norm = math.sqrt(xi * xi + eta * eta + c * c * phi * phi)
    if norm == 0.0:
        return l1
    return (abs(xi) * l1 + abs(eta) * l2 + c * abs(phi) * l3) / norm


@njit(cache=True)
def fastsim_kernel(
    xi, eta, phi, a, b, normal_force, mu, flexibility, speed, elliptical,
    pz, px, py, vx, vy, power_density,
):
    """FASTSIM on the grid given by the shape (ny, nx) of the output arrays.

    Plain floats in, preallocated (ny, nx) float arrays out (pressure, tractions, slip
    velocities, power density). ``elliptical``: True for the Hertz bound, False for the
    parabolic one. Returns (Fx, Fy, Mz, power) [N, N, N m, W].
    """
    ny, nx = pz.shape
    dy = 2.0 * b / ny
    inv_flex = 1.0 / flexibility
    # The pressure shape is separable on this grid: with s_j = sqrt(1 - y_j^2/b^2) and the
    # strip coordinate u_i = x/A(y_j) (the same for all strips), 1 - x^2/a^2 - y^2/b^2 =
    # s_j^2 (1 - u_i^2). Normalised so that the cell sum is exactly N.
    q = np.empty(nx)
    q_sum = 0.0
    for i in range(nx):
        u = 1.0 - (2.0 * i + 1.0) / nx
        q[i] = math.sqrt(1.0 - u * u) if elliptical else 1.0 - u * u
        q_sum += q[i]
    strip_sum = 0.0
    for j in range(ny):
        y = -b + dy * (j + 0.5)
        sj = math.sqrt(max(1.0 - (y / b) ** 2, 0.0))
        strip_sum += (sj if elliptical else sj * sj) * (2.0 * a * sj / nx) * dy
    total = q_sum * strip_sum
    scale = normal_force / total if total > 0.0 else 0.0
    fx = 0.0
    fy = 0.0
    mz = 0.0
    power = 0.0
    for j in range(ny):
        y = -b + dy * (j + 0.5)
        sj = math.sqrt(max(1.0 - (y / b) ** 2, 0.0))
        half = a * sj
        dx = 2.0 * half / nx
        area = dx * dy
        p_strip = scale * (sj if elliptical else sj * sj)
        wx_step = (xi - phi * y) * inv_flex
        tx = 0.0
        ty = 0.0
        sfx = 0.0
        sfy = 0.0
        smz = 0.0
        spow = 0.0
        for i in range(nx):
            x = half - dx * (i + 0.5)
            h = 0.5 * dx if i == 0 else dx
            p = p_strip * q[i]
            pz[j, i] = p
            trial_x = tx - h * wx_step
            # Rigid slip at the midpoint of the step (second order in the spin term).
            trial_y = ty - h * (eta + phi * (x + 0.5 * h)) * inv_flex
            trial2 = trial_x * trial_x + trial_y * trial_y
            bound = mu * p
            if trial2 <= bound * bound:
                tx = trial_x
                ty = trial_y
                vx[j, i] = 0.0
                vy[j, i] = 0.0
                power_density[j, i] = 0.0
            else:
                f = bound / math.sqrt(trial2)
                prev_x = tx
                prev_y = ty
                tx = f * trial_x
                ty = f * trial_y
                g = speed * flexibility / h
                svx = g * (tx - trial_x)
                svy = g * (ty - trial_y)
                # The slip velocity is the mean over the step from the previous cell centre,
                # so it works against the mean traction of that step (midpoint rule).
                dens = -(0.5 * (tx + prev_x) * svx + 0.5 * (ty + prev_y) * svy)
                vx[j, i] = svx
                vy[j, i] = svy
                power_density[j, i] = dens
                spow += dens
            px[j, i] = tx
            py[j, i] = ty
            sfx += tx
            sfy += ty
            smz += x * ty - y * tx
        fx += sfx * area
        fy += sfy * area
        mz += smz * area
        power += spow * area
        # Exit half-step from the last cell centre to the trailing edge, where the bound is
        # zero: the traction drops to zero and the elastic energy L t^2/2 still stored in the
        # particle is dissipated. Booked on the last cell; it makes the summed power telescope
        # to the work rate of the forces.
        h = 0.5 * dx
        trial_x = tx - h * wx_step
        trial_y = ty - h * (eta - phi * (half - 0.5 * h)) * inv_flex
        exit_power = 0.5 * speed * flexibility * (tx * trial_x + ty * trial_y) * dy
        if exit_power > 0.0 and dx > 0.0:
            power_density[j, nx - 1] += exit_power / area
            power += exit_power
    return fx, fy, mz, power


@njit(cache=True)
def fastsim_forces_kernel(
    xi, eta, phi, a, b, normal_force, mu, shear_modulus, poisson, speed, elliptical, nx, ny
):
    """(Fx, Fy, Mz, power) of FASTSIM on an nx-by-ny grid; plain-float kernel for ODE right-hand sides."""
    flex = fastsim_flexibility_kernel(xi, eta, phi, a, b, shear_modulus, poisson)
    pz = np.empty((ny, nx))
    px = np.empty((ny, nx))
    py = np.empty((ny, nx))
    vx = np.empty((ny, nx))
    vy = np.empty((ny, nx))
    dens = np.empty((ny, nx))
    return fastsim_kernel(xi, eta, phi, a, b, normal_force, mu, flex, speed, elliptical,
                          pz, px, py, vx, vy, dens)


@dataclass(frozen=True)
class FastsimResult:
    """Totals [N, N, N m, W] and the local field of one FASTSIM evaluation."""

    fx: float
    fy: float
    mz: float
    power: float
    field: TractionField = field(repr=False)


def _validate(xi, eta, phi, a, b, normal_force, friction, shear_modulus, poisson, speed, nx, ny, bound):
    where = "fastsim"
    values = dict(
        xi=require_finite(xi, "xi", where), eta=require_finite(eta, "eta", where),
        phi=require_finite(phi, "phi (spin) [1/m]", where), a=require_positive(a, "a", where),
        b=require_positive(b, "b", where),
        normal_force=require_positive(normal_force, "normal_force", where),
        shear_modulus=require_positive(shear_modulus, "shear_modulus", where),
        poisson=require_poisson(poisson, where), speed=require_positive(speed, "speed", where),
    )
    friction = float(friction)
    if not (friction >= 0.0 and math.isfinite(friction)):
        raise ContactInputError(f"{where}: friction coefficient must be finite and >= 0, got {friction!r}")
    values["friction"] = friction
    for name, n in (("nx", nx), ("ny", ny)):
        if int(n) != n or n < 2:
            raise ContactInputError(f"{where}: grid size {name} must be an integer >= 2, got {n!r}")
    if bound not in BOUNDS:
        raise ContactInputError(f"{where}: traction bound must be one of {BOUNDS}, got {bound!r}")
    return values


def fastsim(
    xi: float,
    eta: float,
    phi: float,
    a: float,
    b: float,
    normal_force: float,
    friction: float,
    shear_modulus: float,
    poisson: float,
    speed: float = 1.0,
    nx: int = 50,
    ny: int = 50,
    bound: str = "elliptical",
) -> FastsimResult:
    """FASTSIM forces and fields for creepages xi, eta [-], spin phi [1/m] on an a-by-b ellipse.

    normal_force [N], friction coefficient [-], shear_modulus [Pa], poisson [-], rolling speed
    [m/s] (scales slip velocity and power only), grid nx (along x) by ny (strips), bound
    "elliptical" or "parabolic". Forces act on body 1 and oppose its creepage.
    """
    v = _validate(xi, eta, phi, a, b, normal_force, friction, shear_modulus, poisson, speed, nx, ny, bound)
    nx = int(nx)
    ny = int(ny)
    flex = fastsim_flexibility_kernel(v["xi"], v["eta"], v["phi"], v["a"], v["b"],
                                      v["shear_modulus"], v["poisson"])
    arrays = [np.empty((ny, nx)) for _ in range(6)]
    fx, fy, mz, power = fastsim_kernel(
        v["xi"], v["eta"], v["phi"], v["a"], v["b"], v["normal_force"], v["friction"], flex,
        v["speed"], bound == "elliptical", *arrays,
    )
    pz, px, py, vx, vy, dens = arrays
    x, y, dx, dy = strip_grid(v["a"], v["b"], nx, ny)
    field = TractionField(
        x=x, y=y, dx=dx, dy=dy, pressure=pz, traction_x=px, traction_y=py, slip_velocity_x=vx,
        slip_velocity_y=vy, power_density=dens, sliding=(vx != 0.0) | (vy != 0.0), speed=v["speed"],
        a=v["a"], b=v["b"],
    )
    return FastsimResult(fx=fx, fy=fy, mz=mz, power=power, field=field)


def fastsim_numpy(
    xi: float, eta: float, phi: float, a: float, b: float, normal_force: float, mu: float,
    flexibility: float, speed: float, elliptical: bool, nx: int, ny: int,
) -> tuple[float, float, float, float]:
    """The same algorithm in plain numpy (vectorised over strips): reference and benchmark."""
    x, y, dx, dy = strip_grid(a, b, nx, ny)
    r2 = np.maximum(1.0 - (x / a) ** 2 - (y[:, None] / b) ** 2, 0.0)
    shape = np.sqrt(r2) if elliptical else r2
    area = (dx * dy)[:, None]
    pz = shape * (normal_force / np.sum(shape * area))
    tx = np.zeros(ny)
    ty = np.zeros(ny)
    px = np.empty((ny, nx))
    py = np.empty((ny, nx))
    dens = np.empty((ny, nx))
    for i in range(nx):
        h = dx * (0.5 if i == 0 else 1.0)
        trial_x = tx - h * (xi - phi * y) / flexibility
        trial_y = ty - h * (eta + phi * (x[:, i] + 0.5 * h)) / flexibility
        trial = np.hypot(trial_x, trial_y)
        bound = mu * pz[:, i]
        slipping = trial > bound
        f = np.where(slipping, bound / np.where(trial > 0.0, trial, 1.0), 1.0)
        tx = f * trial_x
        ty = f * trial_y
        g = speed * flexibility / h
        vx = np.where(slipping, g * (tx - trial_x), 0.0)
        vy = np.where(slipping, g * (ty - trial_y), 0.0)
        px[:, i] = tx
        py[:, i] = ty
        dens[:, i] = -(tx * vx + ty * vy)
    fx = float(np.sum(px * area))
    fy = float(np.sum(py * area))
    mz = float(np.sum((x * py - y[:, None] * px) * area))
    power = float(np.sum(dens * area))
    return fx, fy, mz, power
