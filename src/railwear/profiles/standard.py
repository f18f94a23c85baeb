"""Standard profiles: the S1002 wheel (EN 13715 / UIC 510-2) and the UIC60 (60E1) rail head.

Sources (facts, see ``tests/data/README.md``): the S1002 section formulas A..H of the
"Netter, DLR" transcription (``s1002_sections.csv``), and the UIC60 head arcs R300/R80/R13
with the 1:20 flank of a public CAD drawing (``uic60_head_arcs.csv``).
"""

from __future__ import annotations

import math

import numpy as np

from .profile import Profile, ProfileError

# ------------------------------------------------------------------------------------ S1002
_S1002_FLANGE_BACK_MM = -70.0
_S1002_FIELD_END_MM = 60.0
# section joints [mm] where the printed coefficients leave jumps (1.2e-4 mm at -35,
# 3.7e-5 mm at -26): blended over +-_BLEND_MM with a C2 smootherstep (so the profile is C2
# there and differs from either formula by at most the jump).
_BLEND_MM = 0.5


def _s1002_a(s):
    return 1.364323640 - 0.066666667 * s


def _s1002_b(s):
    c = (0.0, -3.358537058e-02, 1.565681624e-03, -2.810427944e-05, 5.844240864e-08,
         -1.562379023e-08, 5.309217349e-15, -5.957839843e-12, 2.646656573e-13)
    return np.polynomial.polynomial.polyval(s, c)


def _s1002_c(s):
    c = (4.320221063e03, 1.038384026e03, 1.065501873e02, 6.051367875, 2.054332446e-01,
         4.169739389e-03, 4.687195829e-05, 2.252755540e-07)
    return -np.polynomial.polynomial.polyval(s, c)


def _s1002_d(s):
    return 16.446 - np.sqrt(np.maximum(13.0**2 - (s + 26.210665) ** 2, 0.0))


def _s1002_e(s):
    return -93.576667419 - 2.747477419 * s


def _s1002_f(s):
    return 8.834924130 + np.sqrt(np.maximum(20.0**2 - (s + 58.558326413) ** 2, 0.0))


def _s1002_g(s):
    return 16.0 + np.sqrt(np.maximum(12.0**2 - (s + 55.0) ** 2, 0.0))


def _s1002_h(s):
    return 9.519259302 + np.sqrt(np.maximum(20.5**2 - (s + 49.5) ** 2, 0.0))


def _smootherstep(x):
    x = np.clip(x, 0.0, 1.0)
    return x * x * x * (x * (6.0 * x - 15.0) + 10.0)


def s1002_radius_increase(s_mm) -> np.ndarray:
    """S1002 F(s) [mm]: radius increase over the nominal radius at s [mm] from the taping line.

    s < 0 towards the flange, -70 <= s <= 60. Sections A..H (EN 13715); the small jumps of the
    printed coefficients at s = -35 and -26 are blended over +-0.5 mm (C2).
    """
    s = np.asarray(s_mm, dtype=float)
    if np.any((s < _S1002_FLANGE_BACK_MM - 1e-9) | (s > _S1002_FIELD_END_MM + 1e-9)):
        raise ProfileError(f"S1002 is defined for -70 <= s <= 60 mm, got s in [{s.min()}, {s.max()}]")
    out = np.select(
        [s >= 32.15796, s >= -26.0, s >= -35.0, s >= -38.426669071, s >= -39.764473993,
         s >= -49.662510381, s >= -62.764705882],
        [_s1002_a(s), _s1002_b(s), _s1002_c(s), _s1002_d(s), _s1002_e(s), _s1002_f(s), _s1002_g(s)],
        default=_s1002_h(s),
    )
    for joint, left, right in ((-35.0, _s1002_d, _s1002_c), (-26.0, _s1002_c, _s1002_b)):
        near = np.abs(s - joint) < _BLEND_MM
        if near.any():
            w = _smootherstep((s[near] - (joint - _BLEND_MM)) / (2 * _BLEND_MM))
            out[near] = (1.0 - w) * left(s[near]) + w * right(s[near])
    return out


def s1002(step_mm: float = 0.1, smoothing: float = 0.0) -> Profile:
    """S1002 wheel profile (right wheel, flange at -y), points about ``step_mm`` apart along
    the curve; y = s, z = F(s) (downward = radius increase), flange back at y = -70 mm."""
    if not (0.001 <= step_mm <= 5.0):
        raise ProfileError(f"s1002: step_mm must be in [0.001, 5], got {step_mm!r}")
    s_dense = np.linspace(_S1002_FLANGE_BACK_MM, _S1002_FIELD_END_MM, 260001)
    f_dense = s1002_radius_increase(s_dense)
    arc = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(s_dense), np.diff(f_dense)))])
    n = int(math.ceil(arc[-1] / step_mm)) + 1
    s = np.interp(np.linspace(0.0, arc[-1], n), arc, s_dense)
    s[0], s[-1] = _S1002_FLANGE_BACK_MM, _S1002_FIELD_END_MM
    f = s1002_radius_increase(s)
    return Profile(s * 1e-3, f * 1e-3, kind="wheel", smoothing=smoothing, name="S1002",
                   source="EN 13715 S1002 sections A-H", flange_back_y=_S1002_FLANGE_BACK_MM * 1e-3)


# ------------------------------------------------------------------------------------ UIC60
_UIC60_HEIGHT_MM = 172.0
# (radius, centre y, centre z, start y, start z, end y, end z) for the +y half, z up from foot
_UIC60_HEAD = (
    (300.0, 0.0, -128.0, 0.0, 172.0, 10.5, 171.816193715),
    (80.0, 7.70031264699, 91.865197782, 10.5, 171.816193715, 26.0, 169.744087367),
    (13.0, 23.0263400623, 157.088758595, 26.0, 169.744087367, 36.0101204677, 157.737947616),
    (None, None, None, 36.0101204677, 157.737947616, 36.6601566282, 144.737224406),  # 1:20 flank
)


def _uic60_half(step_mm: float) -> np.ndarray:
    pts = []
    for r, cy, cz, ys, zs, ye, ze in _UIC60_HEAD:
        if r is None:
            length = math.hypot(ye - ys, ze - zs)
            n = max(2, int(math.ceil(length / step_mm)) + 1)
            u = np.linspace(0.0, 1.0, n)
            seg = np.column_stack([ys + u * (ye - ys), zs + u * (ze - zs)])
        else:
            a0 = math.atan2(zs - cz, ys - cy)
            a1 = math.atan2(ze - cz, ye - cy)
            n = max(2, int(math.ceil(abs(a1 - a0) * r / step_mm)) + 1)
            a = np.linspace(a0, a1, n)
            seg = np.column_stack([cy + r * np.cos(a), cz + r * np.sin(a)])
        pts.append(seg if not pts else seg[1:])
    return np.vstack(pts)


def inclination_angle(inclination: float) -> float:
    """Rail inclination as a ratio (1/40) -> angle [rad] = atan(ratio)."""
    if not (np.isfinite(inclination) and 0.0 <= inclination <= 0.2):
        raise ProfileError(f"rail inclination must be a ratio in [0, 0.2] (e.g. 1/40), got {inclination!r}")
    return math.atan(inclination)


def incline_rail(rail: Profile, inclination: float) -> Profile:
    """Tilt a right rail (gauge face at -y) towards the track centre by atan(inclination).

    The rail's vertical axis leans towards -y; the crown's highest point moves towards the
    field side (+y). The result is shifted so that its highest point is the origin.
    """
    if rail.kind != "rail":
        raise ProfileError(f"{rail.name or 'profile'}: only rail profiles are inclined")
    ang = inclination_angle(inclination)
    if ang == 0.0:
        return rail
    tilted = rail.rotated(-ang, allow_overhang=True)  # a 1:20 flank turns vertical at 1:20
    y_top, z_top = rail_top(tilted)
    return tilted.shifted(-y_top, -z_top)


def rail_top(rail: Profile) -> tuple[float, float]:
    """Highest point (y, z) [m] of a rail profile (smallest z, z downward)."""
    lo, hi = rail.y_range
    yg = np.linspace(lo, hi, 4001)
    z = rail.height(yg)
    i = int(np.nanargmin(z))
    # refine with golden-section on the visible height around the grid minimum
    a, b = yg[max(i - 1, 0)], yg[min(i + 1, yg.size - 1)]
    g = (math.sqrt(5.0) - 1.0) / 2.0
    for _ in range(60):
        c, d = b - g * (b - a), a + g * (b - a)
        if rail.height(c)[0] < rail.height(d)[0]:
            b = d
        else:
            a = c
    y = 0.5 * (a + b)
    return float(y), float(rail.height(y)[0])


def uic60(inclination: float = 0.0, step_mm: float = 0.1, smoothing: float = 0.0) -> Profile:
    """UIC60 (60E1) rail head, right rail (gauge face at -y), z downward, origin at the highest
    point; inclination 0, 1/40 or 1/20 (any ratio in [0, 0.2]). The head runs from the lower
    end of one 1:20 flank to the other (27.3 mm below the crown)."""
    if not (0.001 <= step_mm <= 5.0):
        raise ProfileError(f"uic60: step_mm must be in [0.001, 5], got {step_mm!r}")
    half = _uic60_half(step_mm)
    full = np.vstack([np.column_stack([-half[::-1, 0], half[::-1, 1]])[:-1], half])
    y = full[:, 0] * 1e-3
    z = (_UIC60_HEIGHT_MM - full[:, 1]) * 1e-3
    rail = Profile(y, z, kind="rail", smoothing=smoothing, name="UIC60",
                   source="UIC60 (60E1) head arcs R300/R80/R13, 1:20 flank")
    if inclination:
        rail = incline_rail(rail, inclination)
        rail = Profile(rail.y, rail.z, kind="rail", smoothing=smoothing, allow_overhang=True,
                       name=f"UIC60 1:{1 / inclination:g}", source=rail.source)
    return rail
