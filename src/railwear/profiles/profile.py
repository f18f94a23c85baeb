"""A wheel or rail cross-section profile as a smooth parametric curve.

Conventions (the SIMPACK / CONTACT convention, used for every profile in railwear):

* ``y`` [m] lateral, positive towards the *field side* (outward) for a right-hand wheel or rail;
  the flange and the gauge face lie at negative ``y``.
* ``z`` [m] vertical, positive **downward**. For a wheel ``z`` is the radius increase over the
  nominal rolling radius (S1002's ``F(s)``); for a rail it is the depth below the profile origin.

The curve is a cubic spline in the chord-length parameter ``t`` [m] through (or, with
``smoothing > 0``, near) the points, so it is C2: normals and curvature are continuous.
Linear in the data with a chord-length parameter, the spline is exactly invariant under
translation, rotation and mirroring, so transformed profiles are built from transformed points.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from scipy.interpolate import BSpline, make_interp_spline, make_smoothing_spline

Kind = Literal["wheel", "rail"]


MAX_POINTS = 200_000  # points of one profile (S1002 at its finest 0.001 mm step has 160 000)
MAX_EXTENT = 1.0  # lateral or vertical extent of a profile [m]


class ProfileError(ValueError):
    """Invalid profile data; the message names the bad value and where it came from."""


def _segments_intersect(p: np.ndarray, chunk: int = 512) -> tuple[int, int] | None:
    """First pair (i, j) of non-adjacent polyline segments that cross, else None."""
    a, b = p[:-1], p[1:]
    n = len(a)
    lo = np.minimum(a, b)
    hi = np.maximum(a, b)
    d = b - a
    for i0 in range(0, n, chunk):
        i1 = min(n, i0 + chunk)
        # bounding-box prefilter, then exact orientation tests
        ov = (
            (lo[i0:i1, None, 0] <= hi[None, :, 0])
            & (hi[i0:i1, None, 0] >= lo[None, :, 0])
            & (lo[i0:i1, None, 1] <= hi[None, :, 1])
            & (hi[i0:i1, None, 1] >= lo[None, :, 1])
        )
        ii, jj = np.nonzero(ov)
        ii = ii + i0
        keep = jj > ii + 1
        ii, jj = ii[keep], jj[keep]
        if ii.size == 0:
            continue

        def cross(u, v):
            return u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]

        o1 = cross(d[ii], a[jj] - a[ii])
        o2 = cross(d[ii], b[jj] - a[ii])
        o3 = cross(d[jj], a[ii] - a[jj])
        o4 = cross(d[jj], b[ii] - a[jj])
        hit = (o1 * o2 < 0) & (o3 * o4 < 0)
        if np.any(hit):
            k = int(np.argmax(hit))
            return int(ii[k]), int(jj[k])
    return None


@dataclass(frozen=True, eq=False)
class Profile:
    """Wheel or rail profile: points (y, z) [m], z downward; smooth C2 spline through them.

    Parameters
    ----------
    y, z : point coordinates [m] (see the module docstring for the axes).
    kind : ``"wheel"`` or ``"rail"``; decides which side is material (rail below, wheel above).
    smoothing : penalty ``lam`` of a cubic smoothing spline [m^3] (scipy
        ``make_smoothing_spline``, parameter = chord length in m); 0 interpolates the points.
    allow_overhang : permit a lateral coordinate that is not monotone (measured gauge corners);
        contact uses the visible envelope then. Self-intersections are always rejected.
    name, source : labels for messages and plots.
    flange_back_y : wheel only, the lateral position of the flange back face [m] in these
        coordinates, if known (S1002: -0.070). Used to place the wheel on the axle.
    meta : free-form header data from a file.
    """

    y: np.ndarray
    z: np.ndarray
    kind: Kind = "rail"
    smoothing: float = 0.0
    allow_overhang: bool = False
    name: str = ""
    source: str = ""
    flange_back_y: float | None = None
    meta: dict = field(default_factory=dict)

    def __post_init__(self):
        where = self.source or self.name or "profile"
        y = np.asarray(self.y, dtype=float).ravel()
        z = np.asarray(self.z, dtype=float).ravel()
        if self.kind not in ("wheel", "rail"):
            raise ProfileError(f"{where}: kind must be 'wheel' or 'rail', got {self.kind!r}")
        if y.shape != z.shape:
            raise ProfileError(f"{where}: y has {y.size} values but z has {z.size}")
        bad = ~(np.isfinite(y) & np.isfinite(z))
        if bad.any():
            i = int(np.argmax(bad))
            raise ProfileError(f"{where}: point {i} is not finite (y={y[i]!r}, z={z[i]!r})")
        # memory bound before any O(n) grid or O(n * 512) intersection test is built: no
        # wheel or rail cross-section spans a metre (a mm file read as m spans kilometres)
        if y.size > MAX_POINTS:
            raise ProfileError(f"{where}: {y.size} points; a profile accepts at most {MAX_POINTS}")
        span = max(float(np.ptp(y)), float(np.ptp(z))) if y.size else 0.0
        if span > MAX_EXTENT:
            raise ProfileError(f"{where}: the points span {span:.6g} m; a wheel or rail profile spans less than "
                               f"{MAX_EXTENT:g} m (coordinates in metres: is the unit right?)")
        if not (np.isfinite(self.smoothing) and self.smoothing >= 0.0):
            raise ProfileError(f"{where}: smoothing must be >= 0, got {self.smoothing!r}")
        # repeated points carry no shape and break the chord-length parameter: drop them
        if y.size > 1:
            step = np.hypot(np.diff(y), np.diff(z))
            keep = np.concatenate([[True], step > 1e-12])
            y, z = y[keep], z[keep]
        if y.size < 4:
            raise ProfileError(f"{where}: needs at least 4 distinct points, got {y.size}")
        dy = np.diff(y)
        monotone = bool(np.all(dy > 0) or np.all(dy < 0))
        if not self.allow_overhang and not monotone:
            i = int(np.argmax(dy * np.sign(y[-1] - y[0]) <= 0))
            raise ProfileError(
                f"{where}: lateral coordinate not strictly monotone at point {i + 1} "
                f"(y={y[i] * 1e3:.6g} -> {y[i + 1] * 1e3:.6g} mm); pass allow_overhang=True "
                "for measured profiles with an overhanging gauge corner"
            )
        # strictly monotone y: non-adjacent segments have disjoint y-ranges and cannot cross
        crossing = None if monotone else _segments_intersect(np.column_stack([y, z]))
        if crossing is not None:
            i, j = crossing
            raise ProfileError(
                f"{where}: profile intersects itself between segment {i} "
                f"(y={y[i] * 1e3:.6g} mm) and segment {j} (y={y[j] * 1e3:.6g} mm)"
            )
        # store in order of increasing y at the ends, so that 'left to right' is the same
        if y[-1] < y[0]:
            y, z = y[::-1].copy(), z[::-1].copy()
        object.__setattr__(self, "y", y)
        object.__setattr__(self, "z", z)
        t = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(y), np.diff(z)))])
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "_spline", self._fit(t, y, z))

    # ----------------------------------------------------------------- construction helpers
    def _fit(self, t, y, z) -> BSpline:
        pts = np.column_stack([y, z])
        if self.smoothing == 0.0:
            return make_interp_spline(t, pts, k=3, bc_type="natural")
        sy = make_smoothing_spline(t, y, lam=self.smoothing)
        sz = make_smoothing_spline(t, z, lam=self.smoothing)
        c = np.column_stack([sy.c, sz.c])
        return BSpline(sy.t, c, 3)

    def _replace(self, y, z, **changes) -> "Profile":
        args = dict(
            kind=self.kind,
            smoothing=self.smoothing,
            allow_overhang=self.allow_overhang,
            name=self.name,
            source=self.source,
            flange_back_y=self.flange_back_y,
            meta=dict(self.meta),
        )
        args.update(changes)
        return Profile(y, z, **args)

    def mirrored(self) -> "Profile":
        """Mirror y -> -y (the flange back position mirrors with it)."""
        fb = None if self.flange_back_y is None else -self.flange_back_y
        return self._replace(-self.y, self.z, flange_back_y=fb)

    def shifted(self, dy: float = 0.0, dz: float = 0.0) -> "Profile":
        """Translate by (dy, dz) [m]."""
        fb = None if self.flange_back_y is None else self.flange_back_y + dy
        return self._replace(self.y + dy, self.z + dz, flange_back_y=fb)

    def rotated(self, angle: float, centre: tuple[float, float] = (0.0, 0.0),
                allow_overhang: bool | None = None) -> "Profile":
        """Rotate by ``angle`` [rad] about ``centre``: positive turns +y towards +z (down).

        A rail's inclination towards the track centre is a negative angle here (see
        :func:`railwear.profiles.incline_rail`). ``allow_overhang`` overrides the profile's
        setting (a tilted flank may become vertical).
        """
        c, s = np.cos(angle), np.sin(angle)
        yc, zc = centre
        dy, dz = self.y - yc, self.z - zc
        over = self.allow_overhang if allow_overhang is None else allow_overhang
        return self._replace(yc + c * dy - s * dz, zc + s * dy + c * dz, flange_back_y=self.flange_back_y,
                             allow_overhang=over)

    def with_smoothing(self, smoothing: float) -> "Profile":
        return self._replace(self.y, self.z, smoothing=smoothing)

    def with_flange_back_y(self, flange_back_y: float | None) -> "Profile":
        """The same points with the flange back position [m] (wheels) set."""
        return self._replace(self.y, self.z, flange_back_y=flange_back_y)

    # ----------------------------------------------------------------- evaluation on the curve
    @property
    def length(self) -> float:
        """Arc length of the point polyline [m]."""
        return float(self.t[-1])

    @property
    def y_range(self) -> tuple[float, float]:
        """Smallest and largest lateral coordinate [m]."""
        return float(np.min(self.y)), float(np.max(self.y))

    def evaluate(self, t, nu: int = 0) -> tuple[np.ndarray, np.ndarray]:
        """Point (nu=0) or nu-th derivative of (y, z) w.r.t. the parameter t [m]."""
        v = self._spline(np.asarray(t, dtype=float), nu)
        return v[..., 0], v[..., 1]

    def _orientation(self) -> float:
        """+1 or -1 so that (-z', y') * orientation is the outward normal (out of material)."""
        # rail material lies below (larger z): outward normal at the top points to -z.
        # With t running towards +y, (-z', y') has n_z = y' > 0 at the top: flip for rails.
        return -1.0 if self.kind == "rail" else 1.0

    def normal(self, t) -> tuple[np.ndarray, np.ndarray]:
        """Outward unit normal (n_y, n_z) at parameter t (out of the material)."""
        dy, dz = self.evaluate(t, 1)
        norm = np.hypot(dy, dz)
        o = self._orientation()
        return o * (-dz) / norm, o * dy / norm

    def curvature(self, t) -> np.ndarray:
        """Signed curvature [1/m] at parameter t; positive where the surface is convex
        (bulging towards the other body, e.g. the rail crown or the flange tip)."""
        dy, dz = self.evaluate(t, 1)
        ddy, ddz = self.evaluate(t, 2)
        k = (dy * ddz - dz * ddy) / np.hypot(dy, dz) ** 3
        # with t towards +y: rail crown z = y^2/2R has k = +1/R (convex) -> keep for rails;
        # wheel flange tip has z'' < 0 (convex for the wheel) -> flip for wheels.
        return k if self.kind == "rail" else -k

    # ----------------------------------------------------------------- visible envelope z(y)
    def visible(self, y_grid) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Height z, slope dz/dy and d2z/dy2 of the visible surface at lateral positions.

        The visible surface is the one the other body meets: the top (smallest z) of a rail,
        the bottom (largest z) of a wheel. Positions outside the profile give NaN.
        """
        yq = np.atleast_1d(np.asarray(y_grid, dtype=float))
        n_dense = max(4000, 8 * self.t.size)
        td = np.linspace(0.0, self.t[-1], n_dense)
        yd, _ = self.evaluate(td)
        sign = np.sign(np.diff(yd))
        # split into runs of monotone y (overhangs give several runs)
        cuts = np.nonzero(sign[1:] != sign[:-1])[0] + 1
        bounds = np.concatenate([[0], cuts, [sign.size]])
        best_z = np.full(yq.shape, np.nan)
        best_dz = np.full(yq.shape, np.nan)
        best_ddz = np.full(yq.shape, np.nan)
        pick_lower = self.kind == "wheel"  # wheel: the largest z (lowest point) is visible
        for a, b in zip(bounds[:-1], bounds[1:]):
            if sign[a] == 0:
                continue
            ys = yd[a : b + 1]
            ts = td[a : b + 1]
            if sign[a] < 0:
                ys, ts = ys[::-1], ts[::-1]
            inside = (yq >= ys[0]) & (yq <= ys[-1])
            if not inside.any():
                continue
            tq = np.interp(yq[inside], ys, ts)
            for _ in range(4):  # Newton on y(t) = yq, from the dense linear guess
                yv, _ = self.evaluate(tq)
                d1y, _ = self.evaluate(tq, 1)
                safe = np.abs(d1y) > 1e-9
                tq = np.where(safe, tq - (yv - yq[inside]) / np.where(safe, d1y, 1.0), tq)
                tq = np.clip(tq, min(ts[0], ts[-1]), max(ts[0], ts[-1]))
            _, zq = self.evaluate(tq)
            d1y, d1z = self.evaluate(tq, 1)
            d2y, d2z = self.evaluate(tq, 2)
            with np.errstate(divide="ignore", invalid="ignore"):
                dz = d1z / d1y
                ddz = (d2z * d1y - d1z * d2y) / d1y**3
            cur = best_z[inside]
            better = np.isnan(cur) | ((zq > cur) if pick_lower else (zq < cur))
            idx = np.nonzero(inside)[0][better]
            best_z[idx] = zq[better]
            best_dz[idx] = dz[better]
            best_ddz[idx] = ddz[better]
        return best_z, best_dz, best_ddz

    def height(self, y) -> np.ndarray:
        """Visible height z(y) [m] (see :meth:`visible`)."""
        return self.visible(y)[0]

    def parameter_at(self, y) -> np.ndarray:
        """Parameter t of the visible point at lateral position(s) y [m]."""
        yq = np.atleast_1d(np.asarray(y, dtype=float))
        zq = self.height(yq)
        td = np.linspace(0.0, self.t[-1], max(4000, 8 * self.t.size))
        yd, zd = self.evaluate(td)
        out = np.empty(yq.shape)
        for k, (yy, zz) in enumerate(zip(yq, zq)):
            i = int(np.argmin(np.hypot(yd - yy, zd - zz)))
            out[k] = td[i]
        for _ in range(4):
            yv, _ = self.evaluate(out)
            d1y, _ = self.evaluate(out, 1)
            out = out - (yv - yq) / np.where(np.abs(d1y) > 1e-9, d1y, np.inf)
        return out

    def distance_to(self, y_pts, z_pts) -> np.ndarray:
        """Shortest distance [m] from points to the spline curve (for comparing profiles)."""
        yp = np.atleast_1d(np.asarray(y_pts, dtype=float))
        zp = np.atleast_1d(np.asarray(z_pts, dtype=float))
        td = np.linspace(0.0, self.t[-1], max(20000, 20 * self.t.size))
        yd, zd = self.evaluate(td)
        out = np.empty(yp.shape)
        for k in range(yp.size):
            i = int(np.argmin((yd - yp[k]) ** 2 + (zd - zp[k]) ** 2))
            tk = td[i]
            for _ in range(6):  # Newton on (r(t) - p) . r'(t) = 0
                (y0, z0), (y1, z1), (y2, z2) = (
                    self.evaluate(tk),
                    self.evaluate(tk, 1),
                    self.evaluate(tk, 2),
                )
                f = (y0 - yp[k]) * y1 + (z0 - zp[k]) * z1
                df = y1 * y1 + z1 * z1 + (y0 - yp[k]) * y2 + (z0 - zp[k]) * z2
                tk = float(np.clip(tk - f / df, 0.0, self.t[-1]))
            y0, z0 = self.evaluate(tk)
            out[k] = np.hypot(y0 - yp[k], z0 - zp[k])
        return out

    def __repr__(self) -> str:
        lo, hi = self.y_range
        return (
            f"Profile({self.kind}, {self.name or self.source or 'unnamed'}, {self.y.size} points, "
            f"y {lo * 1e3:.3f}..{hi * 1e3:.3f} mm, smoothing={self.smoothing:g})"
        )
