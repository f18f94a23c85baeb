"""Plain numpy/scipy contact search: the slow, obvious reference for the numba kernels.

Same model as :mod:`railwear.geometry.kernels` (vertical distance over the wheel profile,
roll from d_R = d_L), written with vectorised numpy over every wheel node,
``scipy.optimize.minimize_scalar`` for the local refinement and ``brentq`` for the roll.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import brentq, minimize_scalar


def _hermite(x0, h, f, df, x):
    x = np.asarray(x, dtype=float)
    s = (x - x0) / h
    out = np.full(x.shape, np.nan)
    ok = (s >= 0) & (s <= f.size - 1)
    i = np.minimum(s[ok].astype(int), f.size - 2)
    t = s[ok] - i
    m0, m1 = df[i] * h, df[i + 1] * h
    out[ok] = ((2 * t**3 - 3 * t**2 + 1) * f[i] + (t**3 - 2 * t**2 + t) * m0
               + (-2 * t**3 + 3 * t**2) * f[i + 1] + (t**3 - t**2) * m1)
    return out


def _wheel_points(side, u, w, dw, y, roll, yaw):
    rho = side.r0 + w
    eta = side.e0 + u
    cphi, sphi, cpsi, spsi = np.cos(roll), np.sin(roll), np.cos(yaw), np.sin(yaw)
    a, b = cpsi, spsi * sphi
    c = -dw * spsi * cphi
    theta = np.arcsin(np.clip(c / np.hypot(a, b), -1, 1)) - np.arctan2(b, a)
    xi, zeta = rho * np.sin(theta), rho * np.cos(theta)
    eta1 = eta * cphi - zeta * sphi
    zeta1 = eta * sphi + zeta * cphi
    return y + xi * spsi + eta1 * cpsi, zeta1


def _gap(side, u, y, roll, yaw):
    w = _hermite(side.u0, side.hu, side.zw, side.dzw, u)
    if yaw == 0.0:
        dw = np.zeros_like(w)  # the slope only enters through the yaw
    else:  # slope of the Hermite interpolant by central difference
        dw = (_hermite(side.u0, side.hu, side.zw, side.dzw, np.asarray(u) + 1e-7)
              - _hermite(side.u0, side.hu, side.zw, side.dzw, np.asarray(u) - 1e-7)) / 2e-7
        dw = np.where(np.isfinite(dw), dw, 0.0)
    yy, zz = _wheel_points(side, np.asarray(u, dtype=float), w, dw, y, roll, yaw)
    r = _hermite(side.y0r, side.hr, side.zr, side.dzr, yy)
    d = r - zz
    return np.where(np.isfinite(d), d, np.inf)


def side_minimum(side, y, roll, yaw=0.0):
    """Global minimum of d(u) on one side (local frame): (u, d)."""
    u = side.u0 + side.hu * np.arange(side.zw.size)
    w, dw = side.zw, side.dzw
    yy, zz = _wheel_points(side, u, w, dw, y, roll, yaw)
    d = _hermite(side.y0r, side.hr, side.zr, side.dzr, yy) - zz
    d = np.where(np.isfinite(d), d, np.inf)
    k = int(np.argmin(d))
    lo, hi = u[max(k - 1, 0)], u[min(k + 1, u.size - 1)]
    res = minimize_scalar(lambda v: float(_gap(side, np.array([v]), y, roll, yaw)[0]),
                          bounds=(lo, hi), method="bounded", options={"xatol": 1e-10})
    return float(res.x), float(res.fun)


def reference_contact(geometry, y: float, yaw: float = 0.0) -> dict:
    """Rigid contact at shift y [m]: roll [rad], axle z, per side wheel contact u [m], rolling
    radius [m] and delta_r [m], by numpy + scipy."""
    R, L = geometry.right, geometry.left

    def f(phi):
        return side_minimum(R, y, phi, yaw)[1] - side_minimum(L, -y, -phi, -yaw)[1]

    phi = brentq(f, -0.05, 0.05, xtol=1e-14)
    ur, dr_ = side_minimum(R, y, phi, yaw)
    ul, dl = side_minimum(L, -y, -phi, -yaw)
    rho_r = R.r0 + float(_hermite(R.u0, R.hu, R.zw, R.dzw, np.array([ur]))[0])
    rho_l = L.r0 + float(_hermite(L.u0, L.hu, L.zw, L.dzw, np.array([ul]))[0])
    return {"roll": phi, "axle_z": 0.5 * (dr_ + dl), "wheel_contact_right": ur, "wheel_contact_left": ul,
            "rolling_radius_right": rho_r, "rolling_radius_left": rho_l, "delta_r": rho_r - rho_l}


def reference_table(geometry, shifts, yaw: float = 0.0) -> np.ndarray:
    """delta_r [m] for each shift, by :func:`reference_contact`."""
    return np.array([reference_contact(geometry, float(s), yaw)["delta_r"] for s in shifts])
