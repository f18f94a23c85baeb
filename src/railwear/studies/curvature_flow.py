"""Curvature-driven flow of a closed planar curve: the paper's test of the outer schemes.

Paper sec. 1, eq. (1) with the speed law F = -kappa (Fig. 1): every point of the boundary
moves along the outer unit normal n with speed -kappa, kappa > 0 where the domain is convex,

    dx/dT = -kappa n = kappa n_in        (curve-shortening flow, unit coefficient 1 m^2/s).

Exact facts the tests use: a circle shrinks as r^2 = r0^2 - 2T; the enclosed area of any
simple closed curve falls as A = A0 - 2 pi T (dA/dT = -integral of kappa ds = -2 pi); a
non-convex embedded curve becomes convex and then shrinks to a round point (Grayson 1987)
and the number of sign changes of kappa never grows (Angenent 1988). A numerical method that
makes "corrugations" (sawtooth oscillations of the front) fails the test (paper, Fig. 1).

Front representation
--------------------
N nodes x_i [m] on the closed curve, counter-clockwise, stored as an (N, 2) array; the state
vector handed to railwear's outer schemes (:mod:`railwear.integrate.outer`) is its flattened
copy (x0, y0, x1, y1, ...), so the study runs the schemes unchanged.

- Curvature: the circle through three neighbouring nodes (Menger curvature). Its curvature
  vector K_i = kappa_i n_in,i is exact on any circle whatever the node spacing, so the
  circle test measures the time integration alone; on equal-arc-length nodes it agrees with
  the central second difference d^2x/ds^2 to O(h^2) (tested against an ellipse). The
  velocity of node i is K_i.
- Redistribution: after every accepted step the nodes are moved to equal arc length along
  the periodic cubic spline through them (chord-length parameter), node 0 fixed; this
  removes the tangential drift and clustering without moving the curve by more than the
  spline's O(h^4) error. Linear (polygon) resampling is *not* used: it cuts corners by
  O(kappa h^2) at every step, which at dT ~ h^2 would add an O(1) error to the speed.
- Stability of the explicit schemes: for a normal sawtooth of amplitude d on nodes spaced
  h the stencil gives K = -4 d / h^2, the stiffest mode. Euler's and Heun's stability
  intervals on the negative real axis are both [-2, 0], hence dT <= h^2 / 2
  (:func:`explicit_step_limit`; ``courant`` = dT / h_min^2 below, limit 0.5). Above it the
  sawtooth grows by |R(-4 courant)| per step, R the scheme's stability polynomial
  (:func:`sawtooth_amplification`).

Plain numpy for the curvature, the rate and the diagnostics: a front has ~100 nodes and each
is one vectorised expression. The redistribution is one numba kernel
(:func:`redistribute_kernel`, checked against the scipy reference
:func:`redistribute_reference`) because building scipy's spline costs ~1 ms, i.e. most of a
step, and the study takes thousands of steps.

Lengths in metres, slow time T in seconds, curvature in 1/m.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numba import njit

from railwear.integrate.outer import AdaptiveHeun, ExplicitEuler, Heun, OuterScheme

MIN_NODES = 8
STABILITY_COURANT = 0.5  # dT <= 0.5 h^2 for Euler and Heun with the three-point stencil

_GAUSS_POINTS, _GAUSS_WEIGHTS = np.polynomial.legendre.leggauss(8)


class CurvatureFlowError(ValueError):
    """A front or a run option that the curvature-flow study cannot use."""


# --------------------------------------------------------------------------- fronts


def _following(a: np.ndarray) -> np.ndarray:
    """a[i + 1] (cyclic); cheaper than np.roll for the small arrays here."""
    return np.concatenate((a[1:], a[:1]))


def _previous(a: np.ndarray) -> np.ndarray:
    """a[i - 1] (cyclic)."""
    return np.concatenate((a[-1:], a[:-1]))


def checked_front(points, source: str = "front") -> np.ndarray:
    """Validated (N, 2) float array of nodes [m], oriented counter-clockwise.

    A clockwise input is returned reversed (node 0 kept first). Raises
    :class:`CurvatureFlowError` naming ``source`` for a bad shape, non-finite values,
    fewer than ``MIN_NODES`` nodes or two coincident neighbours."""
    array = np.asarray(points, dtype=np.float64)
    if array.ndim != 2 or array.shape[1] != 2:
        raise CurvatureFlowError(f"{source}: nodes must be an (N, 2) array, got shape {array.shape}")
    if array.shape[0] < MIN_NODES:
        raise CurvatureFlowError(f"{source}: need at least {MIN_NODES} nodes, got {array.shape[0]}")
    bad = np.flatnonzero(~np.isfinite(array).all(axis=1))
    if bad.size:
        raise CurvatureFlowError(f"{source}: node {bad[0]} is {array[bad[0]].tolist()} (not finite)")
    chords = node_spacings(array)
    scale = float(np.max(np.abs(array - array.mean(axis=0))))
    tiny = np.flatnonzero(chords <= 1e-12 * max(scale, 1e-300))
    if tiny.size:
        i = int(tiny[0])
        raise CurvatureFlowError(f"{source}: nodes {i} and {(i + 1) % len(array)} coincide at {array[i].tolist()}")
    if polygon_area(array) < 0.0:
        array = np.concatenate([array[:1], array[:0:-1]])
    return np.ascontiguousarray(array)


def node_spacings(points: np.ndarray) -> np.ndarray:
    """Chord lengths |x_{i+1} - x_i| [m], cyclic (entry i joins node i and i+1)."""
    return np.linalg.norm(_following(points) - points, axis=1)


def polygon_area(points: np.ndarray) -> float:
    """Signed area [m^2] of the polygon through the nodes (shoelace); > 0 counter-clockwise."""
    x, y = points[:, 0], points[:, 1]
    return 0.5 * float(np.sum(x * _following(y) - _following(x) * y))


def polygon_length(points: np.ndarray) -> float:
    """Perimeter [m] of the polygon through the nodes."""
    return float(np.sum(node_spacings(points)))


def mean_radius(points: np.ndarray) -> float:
    """Mean distance [m] of the nodes from their centroid (the radius, for a circle)."""
    return float(np.mean(np.linalg.norm(points - points.mean(axis=0), axis=1)))


def polar_front(radius_of_angle, n_nodes: int, center=(0.0, 0.0)) -> np.ndarray:
    """Nodes of the star-shaped curve r(theta) [m] at equal arc length (via :func:`redistribute`).

    ``radius_of_angle`` maps angles [rad] to radii [m] (vectorised); sampled densely
    first so that the redistribution sees the exact shape."""
    if n_nodes < MIN_NODES:
        raise CurvatureFlowError(f"polar_front: need at least {MIN_NODES} nodes, got {n_nodes}")
    dense = 8 * n_nodes
    theta = 2.0 * math.pi * np.arange(dense) / dense
    r = np.asarray(radius_of_angle(theta), dtype=np.float64)
    if np.any(~np.isfinite(r)) or np.any(r <= 0.0):
        raise CurvatureFlowError("polar_front: radius_of_angle must give finite radii > 0 on [0, 2 pi)")
    points = np.column_stack([center[0] + r * np.cos(theta), center[1] + r * np.sin(theta)])
    return redistribute(points, n_nodes=n_nodes)


def circle_front(radius: float, n_nodes: int, center=(0.0, 0.0)) -> np.ndarray:
    """``n_nodes`` equally spaced nodes on a circle of ``radius`` [m]."""
    if not (radius > 0 and math.isfinite(radius)):
        raise CurvatureFlowError(f"circle_front: radius must be finite and > 0, got {radius!r}")
    if n_nodes < MIN_NODES:
        raise CurvatureFlowError(f"circle_front: need at least {MIN_NODES} nodes, got {n_nodes}")
    theta = 2.0 * math.pi * np.arange(n_nodes) / n_nodes
    return np.column_stack([center[0] + radius * np.cos(theta), center[1] + radius * np.sin(theta)])


def star_front(n_nodes: int, arms: int = 5, amplitude: float = 0.2, radius: float = 1.0) -> np.ndarray:
    """Star r = radius (1 + amplitude cos(arms theta)) [m], non-convex for
    amplitude > 1 / (1 + arms^2) (r^2 + 2 r'^2 - r r'' < 0 in the valleys)."""
    if not (0.0 <= amplitude < 1.0):
        raise CurvatureFlowError(f"star_front: amplitude must be in [0, 1), got {amplitude!r}")
    return polar_front(lambda t: radius * (1.0 + amplitude * np.cos(arms * t)), n_nodes)


def dumbbell_front(n_nodes: int, neck: float = 0.3, radius: float = 1.0) -> np.ndarray:
    """Peanut/dumbbell r = radius (1 + (1 - neck) cos(2 theta)) [m] with its waist at
    radius*neck; non-convex for neck < 0.8."""
    if not (0.0 < neck <= 1.0):
        raise CurvatureFlowError(f"dumbbell_front: neck must be in (0, 1], got {neck!r}")
    return polar_front(lambda t: radius * (1.0 + (1.0 - neck) * np.cos(2.0 * t)), n_nodes)


# --------------------------------------------------------------------------- curvature


def curvature_vector(points: np.ndarray) -> np.ndarray:
    """Curvature vector K_i = kappa_i n_in,i [1/m] of the circle through x_{i-1}, x_i, x_{i+1}.

    With a = x_{i-1} - x_i, b = x_{i+1} - x_i, the circumcentre c solves 2 (c - x_i).a = |a|^2,
    2 (c - x_i).b = |b|^2; K = (c - x_i) / |c - x_i|^2, written so that collinear nodes give 0
    instead of a division by zero. This is the node velocity of the flow dx/dT = -kappa n."""
    a = _previous(points) - points
    b = _following(points) - points
    aa = np.sum(a * a, axis=1)
    bb = np.sum(b * b, axis=1)
    ab = np.sum((a - b) ** 2, axis=1)
    cross2 = 2.0 * (a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0])
    numerator = np.column_stack([b[:, 1] * aa - a[:, 1] * bb, a[:, 0] * bb - b[:, 0] * aa])
    # |numerator| = |a| |b| |a - b| (the circumradius identity R = |a||b||a-b| / (2 |a x b|))
    return numerator * (cross2 / (aa * bb * ab))[:, None]


def signed_curvature(points: np.ndarray) -> np.ndarray:
    """kappa_i [1/m], > 0 where the (counter-clockwise) front turns left, i.e. is convex:
    4 * signed triangle area / product of the three sides (Menger curvature)."""
    a = points - _previous(points)  # x_i - x_{i-1}
    b = _following(points) - points  # x_{i+1} - x_i
    cross = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    la = np.linalg.norm(a, axis=1)
    lb = np.linalg.norm(b, axis=1)
    lc = np.linalg.norm(a + b, axis=1)
    return 2.0 * cross / (la * lb * lc)


def normal_velocity(points: np.ndarray) -> np.ndarray:
    """Node velocities dx/dT = -kappa n [m/s] of curvature-driven flow (eq. 1, F = -kappa)."""
    return curvature_vector(points)


def explicit_step_limit(points: np.ndarray) -> float:
    """Largest stable step [s] of Euler and Heun for this front: h_min^2 / 2.

    The stencil's stiffest mode (normal sawtooth) has eigenvalue -4 / h^2; both schemes
    are stable on [-2, 0] of the real axis."""
    return STABILITY_COURANT * float(np.min(node_spacings(points))) ** 2


def sawtooth_amplification(scheme: OuterScheme, courant: float) -> float:
    """|R(z)| at z = -4 courant: per-step growth factor of the sawtooth mode at dT = courant h^2.

    R(z) = 1 + z (Euler) or 1 + z + z^2/2 (Heun); > 1 exactly when courant > 0.5."""
    z = -4.0 * courant
    if isinstance(scheme, ExplicitEuler):
        return abs(1.0 + z)
    if isinstance(scheme, Heun | AdaptiveHeun):
        return abs(1.0 + z + 0.5 * z * z)
    raise CurvatureFlowError(f"sawtooth_amplification: no stability polynomial for scheme {scheme!r}")


# --------------------------------------------------------------------------- redistribution


def _periodic_spline(points: np.ndarray):
    from scipy.interpolate import CubicSpline  # reference only; keeps the import light

    closed = np.vstack([points, points[:1]])
    chords = node_spacings(points)
    u = np.concatenate([[0.0], np.cumsum(chords)])
    return CubicSpline(u, closed, bc_type="periodic"), u


def _arc_length(derivative, start: np.ndarray, end: np.ndarray) -> np.ndarray:
    """Integral of |x'(u)| from start to end (8-point Gauss-Legendre, per entry)."""
    half = 0.5 * (end - start)
    nodes = 0.5 * (end + start)[:, None] + half[:, None] * _GAUSS_POINTS[None, :]
    speed = np.linalg.norm(derivative(nodes), axis=-1)
    return half * (speed @ _GAUSS_WEIGHTS)


def spline_arc_lengths(points: np.ndarray) -> np.ndarray:
    """Arc length [m] of each segment of the periodic cubic spline through the nodes."""
    spline, u = _periodic_spline(points)
    return _arc_length(spline.derivative(), u[:-1], u[1:])


def redistribute_reference(points, n_nodes: int | None = None) -> np.ndarray:
    """Slow, obvious reference of :func:`redistribute` built on scipy's periodic CubicSpline."""
    points = checked_front(points, "redistribute_reference")
    n_new = len(points) if n_nodes is None else int(n_nodes)
    spline, u = _periodic_spline(points)
    derivative = spline.derivative()
    segment = _arc_length(derivative, u[:-1], u[1:])
    s_nodes = np.concatenate([[0.0], np.cumsum(segment)])
    total = s_nodes[-1]
    targets = total * np.arange(n_new) / n_new
    j = np.clip(np.searchsorted(s_nodes, targets, side="right") - 1, 0, len(points) - 1)
    t = u[j] + (targets - s_nodes[j]) / segment[j] * (u[j + 1] - u[j])
    for _ in range(30):
        miss = s_nodes[j] + _arc_length(derivative, u[j], t) - targets
        if np.max(np.abs(miss)) <= 1e-12 * total:
            break
        t = np.clip(t - miss / np.linalg.norm(derivative(t), axis=1), u[j], u[j + 1])
    return np.ascontiguousarray(spline(t))


@njit(cache=True)
def _periodic_second_derivatives(points, chords):
    """Second derivatives M_i (per coordinate) of the periodic cubic spline with knots spaced
    ``chords``: h_{i-1} M_{i-1} + 2 (h_{i-1} + h_i) M_i + h_i M_{i+1} = 6 (d_i - d_{i-1}),
    d_i = (x_{i+1} - x_i) / h_i; cyclic tridiagonal, solved by Thomas + Sherman-Morrison."""
    n = points.shape[0]
    sub = np.empty(n)
    diag = np.empty(n)
    sup = np.empty(n)
    rhs = np.empty((n, 2))
    for i in range(n):
        hp = chords[i - 1]
        h = chords[i]
        sub[i] = hp
        sup[i] = h
        diag[i] = 2.0 * (hp + h)
        for k in range(2):
            slope = (points[(i + 1) % n, k] - points[i, k]) / h
            slope_prev = (points[i, k] - points[i - 1, k]) / hp
            rhs[i, k] = 6.0 * (slope - slope_prev)
    corner_top = sub[0]  # row 0, column n-1
    corner_bottom = sup[n - 1]  # row n-1, column 0
    gamma = -diag[0]
    d = diag.copy()
    d[0] -= gamma
    d[n - 1] -= corner_bottom * corner_top / gamma
    correction = np.zeros((n, 1))
    correction[0, 0] = gamma
    correction[n - 1, 0] = corner_bottom
    x = _tridiagonal(sub, d, sup, rhs)
    z = _tridiagonal(sub, d, sup, correction)
    denominator = 1.0 + z[0, 0] + corner_top * z[n - 1, 0] / gamma
    for k in range(2):
        factor = (x[0, k] + corner_top * x[n - 1, k] / gamma) / denominator
        for i in range(n):
            x[i, k] -= factor * z[i, 0]
    return x


@njit(cache=True)
def _tridiagonal(sub, diag, sup, rhs):
    """Thomas algorithm for the non-cyclic part (sub[0], sup[n-1] ignored), several columns."""
    n, m = rhs.shape
    c = np.empty(n)
    x = np.empty((n, m))
    c[0] = sup[0] / diag[0]
    for k in range(m):
        x[0, k] = rhs[0, k] / diag[0]
    for i in range(1, n):
        pivot = diag[i] - sub[i] * c[i - 1]
        c[i] = sup[i] / pivot
        for k in range(m):
            x[i, k] = (rhs[i, k] - sub[i] * x[i - 1, k]) / pivot
    for i in range(n - 2, -1, -1):
        for k in range(m):
            x[i, k] -= c[i] * x[i + 1, k]
    return x


@njit(cache=True)
def _segment_speed(points, chords, second, i, t):
    """|dx/du| on segment i at local parameter t in [0, h_i]."""
    n = points.shape[0]
    h = chords[i]
    j = (i + 1) % n
    speed2 = 0.0
    for k in range(2):
        slope = (points[j, k] - points[i, k]) / h - h * (2.0 * second[i, k] + second[j, k]) / 6.0
        value = slope + t * second[i, k] + 0.5 * t * t * (second[j, k] - second[i, k]) / h
        speed2 += value * value
    return math.sqrt(speed2)


@njit(cache=True)
def _segment_arc(points, chords, second, i, t, gauss_points, gauss_weights):
    """Arc length of segment i from local parameter 0 to t (Gauss-Legendre)."""
    half = 0.5 * t
    total = 0.0
    for q in range(gauss_points.shape[0]):
        total += gauss_weights[q] * _segment_speed(points, chords, second, i, half * (1.0 + gauss_points[q]))
    return half * total


@njit(cache=True)
def redistribute_kernel(points, n_new, gauss_points, gauss_weights):
    """Equal-arc-length nodes on the periodic cubic spline through ``points`` (node 0 kept).

    Chord-length spline parameter; Newton's method on the arc length of the segment that
    holds each target, to 1e-12 of the length. Validated input (no coincident nodes)."""
    n = points.shape[0]
    chords = np.empty(n)
    for i in range(n):
        j = (i + 1) % n
        chords[i] = math.hypot(points[j, 0] - points[i, 0], points[j, 1] - points[i, 1])
    second = _periodic_second_derivatives(points, chords)
    cumulative = np.empty(n + 1)
    cumulative[0] = 0.0
    for i in range(n):
        arc = _segment_arc(points, chords, second, i, chords[i], gauss_points, gauss_weights)
        cumulative[i + 1] = cumulative[i] + arc
    total = cumulative[n]
    out = np.empty((n_new, 2))
    segment = 0
    for k in range(n_new):
        target = total * k / n_new
        while segment < n - 1 and cumulative[segment + 1] <= target:
            segment += 1
        length = cumulative[segment + 1] - cumulative[segment]
        h = chords[segment]
        t = (target - cumulative[segment]) / length * h
        for _ in range(30):
            arc = _segment_arc(points, chords, second, segment, t, gauss_points, gauss_weights)
            miss = cumulative[segment] + arc - target
            if abs(miss) <= 1e-12 * total:
                break
            t -= miss / _segment_speed(points, chords, second, segment, t)
            t = min(max(t, 0.0), h)
        j = (segment + 1) % n
        for c in range(2):
            slope = (points[j, c] - points[segment, c]) / h - h * (2.0 * second[segment, c] + second[j, c]) / 6.0
            out[k, c] = (
                points[segment, c]
                + t * slope
                + 0.5 * t * t * second[segment, c]
                + t * t * t * (second[j, c] - second[segment, c]) / (6.0 * h)
            )
    return out


def redistribute(points, n_nodes: int | None = None) -> np.ndarray:
    """Nodes moved to equal arc length along the periodic cubic spline through ``points``.

    Node 0 stays where it is; ``n_nodes`` (default: as many as given) new nodes are placed
    at arc lengths k L / n_nodes of the spline (chord-length parameter, natural periodic
    conditions), found by Newton's method on the arc length (8-point Gauss-Legendre per
    segment) to 1e-12 L. Kernel :func:`redistribute_kernel`; reference
    :func:`redistribute_reference` (scipy CubicSpline)."""
    points = checked_front(points, "redistribute")
    n_new = len(points) if n_nodes is None else int(n_nodes)
    if n_new < MIN_NODES:
        raise CurvatureFlowError(f"redistribute: need at least {MIN_NODES} nodes, got n_nodes={n_nodes}")
    return redistribute_kernel(points, n_new, _GAUSS_POINTS, _GAUSS_WEIGHTS)


# --------------------------------------------------------------------------- diagnostics


def curvature_sign_changes(points: np.ndarray) -> int:
    """Number of sign changes of kappa around the front (0: convex; 2 per concave bay)."""
    sign = np.sign(signed_curvature(points))
    return int(np.count_nonzero(sign != _following(sign)))


def curvature_total_variation(points: np.ndarray) -> float:
    """Total variation of kappa around the front, sum |kappa_{i+1} - kappa_i| [1/m]."""
    kappa = signed_curvature(points)
    return float(np.sum(np.abs(_following(kappa) - kappa)))


def total_absolute_curvature(points: np.ndarray) -> float:
    """Sum of the absolute turning angles [rad]: integral of |kappa| ds, 2 pi when convex,
    non-increasing under the exact flow."""
    a = points - _previous(points)
    b = _following(points) - points
    turn = np.arctan2(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0], np.sum(a * b, axis=1))
    return float(np.sum(np.abs(turn)))


def sawtooth_amplitude(points: np.ndarray) -> float:
    """Amplitude [m] of the node-to-node (Nyquist) zigzag normal to the front.

    d_i is the offset of x_i from the midpoint of its neighbours along the normal of the chord
    x_{i+1} - x_{i-1}; a smooth front gives smooth d_i (~ kappa h^2 / 2), a sawtooth of
    amplitude delta gives d_i = +-2 delta. Returns |highest Fourier coefficient of d| / 2."""
    previous = _previous(points)
    following = _following(points)
    chord = following - previous
    normal = np.column_stack([-chord[:, 1], chord[:, 0]]) / np.linalg.norm(chord, axis=1)[:, None]
    offset = np.sum((points - 0.5 * (previous + following)) * normal, axis=1)
    return float(np.abs(np.fft.rfft(offset)[-1]) / len(points) / 2.0)


# --------------------------------------------------------------------------- evolution


@dataclass
class FlowInfo:
    """Record of one rate evaluation; ``stop`` ends the run (outer-scheme contract)."""

    stop: bool = False
    reason: str = ""


def flow_rate(values: np.ndarray) -> tuple[np.ndarray, FlowInfo]:
    """Rate function for the outer schemes: flattened node coordinates -> flattened velocities."""
    points = values.reshape(-1, 2)
    if not np.all(np.isfinite(points)):
        return np.zeros_like(values), FlowInfo(True, "non-finite node coordinates")
    if np.min(node_spacings(points)) <= 0.0:
        return np.zeros_like(values), FlowInfo(True, "two nodes coincide")
    velocity = normal_velocity(points)
    if not np.all(np.isfinite(velocity)):
        return np.zeros_like(values), FlowInfo(True, "non-finite curvature")
    return velocity.ravel(), FlowInfo()


@dataclass
class FlowRun:
    """History of one run: per accepted step (index 0 = initial front) and snapshots."""

    scheme: str
    courant: float | None
    times: list = field(default_factory=list)
    steps: list = field(default_factory=list)
    areas: list = field(default_factory=list)
    lengths: list = field(default_factory=list)
    radii: list = field(default_factory=list)
    sign_changes: list = field(default_factory=list)
    total_variation: list = field(default_factory=list)
    absolute_curvature: list = field(default_factory=list)
    sawtooth: list = field(default_factory=list)
    spacing: list = field(default_factory=list)
    snapshots: list = field(default_factory=list)  # (time, (N, 2) array)
    rejected: int = 0
    rate_evaluations: int = 0
    stopped: str = ""

    def record(self, time: float, step: float, points: np.ndarray) -> None:
        self.times.append(time)
        self.steps.append(step)
        self.areas.append(polygon_area(points))
        self.lengths.append(polygon_length(points))
        self.radii.append(mean_radius(points))
        self.sign_changes.append(curvature_sign_changes(points))
        self.total_variation.append(curvature_total_variation(points))
        self.absolute_curvature.append(total_absolute_curvature(points))
        self.sawtooth.append(sawtooth_amplitude(points))
        self.spacing.append(float(np.min(node_spacings(points))))

    def array(self, name: str) -> np.ndarray:
        return np.asarray(getattr(self, name), dtype=np.float64)

    @property
    def final(self) -> np.ndarray:
        return self.snapshots[-1][1]


def evolve(
    points,
    scheme: OuterScheme,
    t_end: float,
    *,
    courant: float = 0.4,
    min_area_fraction: float = 0.0,
    max_steps: int = 200_000,
    snapshot_times=(),
    redistribute_nodes: bool = True,
    max_sawtooth_over_spacing: float = 0.25,
) -> FlowRun:
    """Integrate dx/dT = -kappa n from T = 0 to ``t_end`` [s] with an outer scheme.

    Step: dT = ``courant`` * h_min^2 for the fixed-step schemes (stable for courant <= 0.5,
    see :func:`explicit_step_limit`); an :class:`AdaptiveHeun` starts there and then takes
    its own proposals. Steps are shortened to land on ``snapshot_times`` and ``t_end``. After
    each step the nodes are redistributed (unless ``redistribute_nodes`` is False). Stops
    early when the area falls below ``min_area_fraction`` of the initial one, when the
    sawtooth amplitude exceeds ``max_sawtooth_over_spacing`` * h (an unstable run has made
    its point), or at ``max_steps``; the reason is in ``FlowRun.stopped``."""
    front = checked_front(points, "evolve: initial front")
    if not (t_end > 0 and math.isfinite(t_end)):
        raise CurvatureFlowError(f"evolve: t_end must be finite and > 0, got {t_end!r}")
    adaptive = isinstance(scheme, AdaptiveHeun)
    if not adaptive and not (courant > 0 and math.isfinite(courant)):
        raise CurvatureFlowError(f"evolve: courant (dT / h_min^2) must be > 0, got {courant!r}")
    if not (0.0 <= min_area_fraction < 1.0):
        raise CurvatureFlowError(f"evolve: min_area_fraction must be in [0, 1), got {min_area_fraction!r}")
    targets = sorted({float(t) for t in snapshot_times if 0.0 < float(t) < t_end} | {float(t_end)})

    run = FlowRun(scheme=scheme.name, courant=None if adaptive else courant)
    time = 0.0
    area0 = polygon_area(front)
    run.record(time, 0.0, front)
    run.snapshots.append((time, front.copy()))
    values = front.ravel().copy()
    rate_at_values, _ = flow_rate(values)
    run.rate_evaluations += 1
    proposal = courant * float(np.min(node_spacings(front))) ** 2
    for _ in range(max_steps):
        target = next(t for t in targets if t > time)
        if adaptive:
            dT = proposal
        else:
            dT = courant * float(np.min(node_spacings(front))) ** 2
        dT = min(dT, target - time)

        def counted_rate(v):
            run.rate_evaluations += 1
            return flow_rate(v)

        result = scheme.step(counted_rate, values, rate_at_values, dT)
        run.rejected += result.rejected
        if result.stopped:
            reason = next((i.reason for i in result.infos if getattr(i, "stop", False)), "stopped")
            run.stopped = f"scheme stopped at T = {time + result.step:.6g} s: {reason}"
            break
        time = time + result.step if abs(time + result.step - target) > 1e-14 * target else target
        proposal = result.next_step
        new = result.values.reshape(-1, 2)
        if not np.all(np.isfinite(new)) or polygon_area(new) <= 0.0:
            run.stopped = f"front lost at T = {time:.6g} s: non-finite or inverted (area <= 0)"
            break
        try:
            front = redistribute(new) if redistribute_nodes else checked_front(new, "evolve")
        except CurvatureFlowError as error:
            run.stopped = f"front lost at T = {time:.6g} s: {error}"
            break
        values = front.ravel().copy()
        rate_at_values, info = flow_rate(values)
        run.rate_evaluations += 1
        run.record(time, result.step, front)
        if time in targets:
            run.snapshots.append((time, front.copy()))
        if info.stop:
            run.stopped = f"rate undefined at T = {time:.6g} s: {info.reason}"
            break
        if time >= t_end:
            run.stopped = "t_end"
            break
        if polygon_area(front) < min_area_fraction * area0:
            run.stopped = f"area below {min_area_fraction:g} A0"
            break
        if run.sawtooth[-1] > max_sawtooth_over_spacing * run.spacing[-1]:
            run.stopped = f"sawtooth above {max_sawtooth_over_spacing:g} h (unstable)"
            break
    else:
        run.stopped = f"max_steps = {max_steps}"
    if not run.snapshots or run.snapshots[-1][0] != run.times[-1]:
        run.snapshots.append((run.times[-1], front.copy()))
    return run


def circle_errors(run: FlowRun, r0: float) -> np.ndarray:
    """Relative error of r^2 against r0^2 - 2T at each recorded time (r = mean node radius)."""
    times = run.array("times")
    exact = r0**2 - 2.0 * times
    return run.array("radii") ** 2 / exact - 1.0


# --------------------------------------------------------------------------- the study


def _schemes():
    return {
        "euler": ExplicitEuler(),
        "heun": Heun(),
        "adaptive": AdaptiveHeun(tolerance=1e-5, min_step=1e-10, max_step=0.05),
    }


def run_study(out: Path) -> list[Path]:
    """Run the curvature-flow study (paper Fig. 1) and write its figures and numbers to ``out``.

    1. Circle r0 = 1 m, 128 nodes, to r = r0/4 with Euler, Heun (courant 0.4) and adaptive
       Heun (tolerance 1e-5 m): r^2(T) against r0^2 - 2T.
    2. Five-armed star (amplitude 0.2) and a dumbbell (waist 0.5 m), 128 nodes, Heun at
       courant 0.4 until 2 % of the area is left: fronts at several times (Fig. 1), when each
       becomes convex, the area against A0 - 2 pi T, the inflection count.
    3. Explicit step limit: Euler on the star at courant 0.45 and 0.55 (limit 0.5) for the
       same slow time, and on a circle with a seeded 1e-9 m zigzag; the sawtooth amplitude
       per step against |R(-4 courant)|^n.
    4. Adaptive Heun on the star: its steps against the explicit limit h^2/2.

    Writes ``curvature_flow_fronts.png``, ``curvature_flow_circle.png``,
    ``curvature_flow_step_limit.png``, ``curvature_flow_circle.csv`` and
    ``curvature_flow_summary.json``; returns their paths.
    """
    from railwear.plots import curvature_flow as plots

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    summary: dict = {"speed_law": "F = -kappa (paper eq. 1, Fig. 1)"}

    # 1. circle
    r0 = 1.0
    t_circle = 0.5 * (r0**2 - (r0 / 4.0) ** 2)
    circle_runs = {}
    for name, scheme in _schemes().items():
        circle_runs[name] = evolve(circle_front(r0, 128), scheme, t_circle, courant=0.4)
    summary["circle"] = {
        name: {
            "max_relative_error_r2": float(np.max(np.abs(circle_errors(run, r0)))),
            "final_radius_m": run.radii[-1],
            "steps": len(run.times) - 1,
            "rejected": run.rejected,
            "rate_evaluations": run.rate_evaluations,
        }
        for name, run in circle_runs.items()
    }
    csv = out / "curvature_flow_circle.csv"
    with csv.open("w") as stream:
        stream.write("scheme,time_s,radius_m,r2_exact_m2,relative_error_r2\n")
        for name, run in circle_runs.items():
            errors = circle_errors(run, r0)
            stride = max(1, len(run.times) // 200)
            for k in list(range(0, len(run.times), stride)) + [len(run.times) - 1]:
                t = run.times[k]
                stream.write(f"{name},{t:.9g},{run.radii[k]:.9g},{r0**2 - 2 * t:.9g},{errors[k]:.3e}\n")
    written.append(csv)
    written.append(plots.plot_circle(circle_runs, r0, out / "curvature_flow_circle.png"))

    # 2. non-convex fronts
    shapes = {
        "star: 5 arms, r = 1 + 0.2 cos 5 theta": star_front(128),
        "dumbbell: r = 1 + 0.5 cos 2 theta": dumbbell_front(128, neck=0.5),
    }
    shape_runs, convex_indices = {}, {}
    summary["non_convex"] = {}
    for title, front in shapes.items():
        area0 = polygon_area(front)
        extinction = area0 / (2.0 * math.pi)
        snapshot_times = [f * extinction for f in (0.02, 0.06, 0.12, 0.2, 0.35, 0.5, 0.7, 0.9)]
        run = evolve(front, Heun(), extinction, courant=0.4, min_area_fraction=0.02, snapshot_times=snapshot_times)
        changes = np.asarray(run.sign_changes)
        convex_index = int(np.flatnonzero(changes == 0)[0]) if np.any(changes == 0) else None
        times = run.array("times")
        shape_runs[title] = run
        convex_indices[title] = convex_index
        summary["non_convex"][title] = {
            "scheme": "heun, courant 0.4, 128 nodes",
            "initial_area_m2": area0,
            "exact_extinction_time_s": extinction,
            "initial_sign_changes": int(changes[0]),
            "sign_changes_ever_grow": bool(np.any(np.diff(changes) > 0)),
            "curvature_total_variation_initial_per_m": run.total_variation[0],
            "curvature_total_variation_max_increase_per_m": float(np.max(np.diff(run.total_variation))),
            "convex_at_time_s": None if convex_index is None else float(times[convex_index]),
            "area_fraction_when_convex": None if convex_index is None else run.areas[convex_index] / area0,
            "max_area_error_vs_A0_minus_2piT_over_A0": float(
                np.max(np.abs(run.array("areas") - (area0 - 2 * math.pi * times))) / area0
            ),
            "max_sawtooth_over_spacing": float(np.max(run.array("sawtooth") / run.array("spacing"))),
            "steps": len(times) - 1,
            "stopped": run.stopped,
        }
    written.append(plots.plot_fronts(shape_runs, out / "curvature_flow_fronts.png", convex_indices))

    # 3. explicit step limit: the star, shown where the unstable run's zigzag is largest
    star = star_front(128)
    probe = evolve(star, ExplicitEuler(), 0.2 * polygon_area(star) / (2 * math.pi), courant=0.55)
    t_show = probe.times[int(np.argmax(probe.array("sawtooth") / probe.array("spacing")))]
    limit_runs = {c: evolve(star, ExplicitEuler(), t_show, courant=c) for c in (0.45, 0.55)}
    seeded_runs = {c: evolve(seeded_sawtooth(circle_front(1.0, 128), 1e-9), ExplicitEuler(), 0.05, courant=c)
                   for c in (0.45, 0.55)}
    summary["step_limit"] = {
        "limit": "dT <= h_min^2 / 2 (Euler and Heun)",
        **{
            f"star_courant_{c}": {
                "max_sawtooth_over_spacing": float(np.max(run.array("sawtooth") / run.array("spacing"))),
                "initial_sawtooth_over_spacing": run.sawtooth[0] / run.spacing[0],
                "max_sign_changes": int(max(run.sign_changes)),
                "initial_sign_changes": int(run.sign_changes[0]),
            }
            for c, run in limit_runs.items()
        },
        **{
            f"seeded_circle_courant_{c}": {
                "predicted_amplification": sawtooth_amplification(ExplicitEuler(), c),
                "measured_amplification": measured_amplification(run),
            }
            for c, run in seeded_runs.items()
        },
    }
    written.append(plots.plot_step_limit(limit_runs, out / "curvature_flow_step_limit.png", seeded_runs))

    # 4. the error-controlled scheme on the star: where does its step settle?
    adaptive = evolve(star, _schemes()["adaptive"], polygon_area(star) / (2 * math.pi), min_area_fraction=0.02)
    ratio = adaptive.array("steps")[1:] / (STABILITY_COURANT * adaptive.array("spacing")[:-1] ** 2)
    summary["adaptive_on_star"] = {
        "tolerance_m": _schemes()["adaptive"].tolerance,
        "steps": len(ratio),
        "rejected": adaptive.rejected,
        "median_step_over_explicit_limit": float(np.median(ratio)),
        "max_step_over_explicit_limit": float(np.max(ratio)),
        "sign_changes_ever_grow": bool(np.any(np.diff(adaptive.sign_changes) > 0)),
        "max_sawtooth_over_spacing": float(np.max(adaptive.array("sawtooth") / adaptive.array("spacing"))),
        "curvature_total_variation_max_increase_per_m": float(np.max(np.diff(adaptive.total_variation))),
    }

    path = out / "curvature_flow_summary.json"
    path.write_text(json.dumps(summary, indent=2))
    written.append(path)
    return written


def seeded_sawtooth(points, amplitude: float) -> np.ndarray:
    """The front with a normal zigzag +-``amplitude`` [m] on alternate nodes (even count),
    to measure the growth factor of the stiffest mode from a known start."""
    points = checked_front(points, "seeded_sawtooth")
    if len(points) % 2:
        raise CurvatureFlowError(f"seeded_sawtooth: needs an even node count, got {len(points)}")
    chord = _following(points) - _previous(points)
    outward = np.column_stack([chord[:, 1], -chord[:, 0]]) / np.linalg.norm(chord, axis=1)[:, None]
    sign = np.where(np.arange(len(points)) % 2 == 0, 1.0, -1.0)
    return points + amplitude * sign[:, None] * outward


def measured_amplification(run: FlowRun, floor: float = 1e-13, ceiling: float = 1e-2) -> float:
    """Per-step growth factor of the sawtooth amplitude a_n (relative to the spacing h_n):
    the geometric mean of a_n / a_{n-1} over the full-length steps (dT = courant h^2; steps
    shortened to land on a snapshot or t_end amplify differently) with both amplitudes
    between ``floor`` (round-off) and ``ceiling`` (still linear). NaN if fewer than 5."""
    ratio = run.array("sawtooth") / run.array("spacing")
    steps = run.array("steps")
    spacing = run.array("spacing")
    if run.courant is None:
        full = np.ones(len(steps), dtype=bool)
    else:
        full = np.abs(steps / (run.courant * np.concatenate([[np.nan], spacing[:-1]]) ** 2) - 1.0) < 1e-6
    use = full[1:] & (ratio[1:] > floor) & (ratio[:-1] > floor) & (ratio[1:] < ceiling) & (ratio[:-1] < ceiling)
    if np.count_nonzero(use) < 5:
        return float("nan")
    return float(np.exp(np.mean(np.log(ratio[1:][use] / ratio[:-1][use]))))
