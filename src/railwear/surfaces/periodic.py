"""Periodic wheel surfaces r(tau): the wear-evolving geometry of the outer loop.

The wear state is always the vector ``u`` of nodal radii on a uniform angular grid
``tau_i = 2 pi i / n`` (paper sec. 4.1, eq. 19). A surface class decides how r(tau) is
represented between (or through) the nodes; kernels see it as ``(kind, coefficients)``
(see :mod:`railwear.surfaces.kernels`).

Subclass contract (``PeriodicSurface``)
---------------------------------------
- ``__init__(values, ...)`` takes nodal radii [m] (length n >= 8, finite, positive) and
  any representation options; it computes ``coefficients`` once.
- ``kind`` is the kernel kind constant; ``coefficients`` a C-contiguous float64 array.
- ``with_values(values)`` returns a new surface of the same class and options.
- ``options()`` returns the keyword options needed to rebuild it (stored with results).
Surfaces are immutable: an update makes a new object.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod

import numpy as np

from railwear.surfaces import kernels

MIN_NODES = 8


class SurfaceError(ValueError):
    """A surface was given values it cannot represent."""


def node_angles(n_nodes: int) -> np.ndarray:
    """Uniform grid tau_i = 2 pi i / n [rad], i = 0..n-1."""
    return 2.0 * math.pi * np.arange(n_nodes) / n_nodes


def _checked_values(values, source: str) -> np.ndarray:
    array = np.ascontiguousarray(values, dtype=np.float64)
    if array.ndim != 1:
        raise SurfaceError(f"{source}: nodal radii must be a 1-D array, got shape {array.shape}")
    if array.shape[0] < MIN_NODES:
        raise SurfaceError(f"{source}: need at least {MIN_NODES} nodes, got {array.shape[0]}")
    bad = np.flatnonzero(~np.isfinite(array))
    if bad.size:
        raise SurfaceError(f"{source}: radius at node {bad[0]} is {float(array[bad[0]])!r} (not finite)")
    if np.any(array <= 0.0):
        first = int(np.flatnonzero(array <= 0.0)[0])
        raise SurfaceError(f"{source}: radius at node {first} is {float(array[first])!r} m (must be > 0)")
    return array


class PeriodicSurface(ABC):
    """A periodic radius function r(tau) [m] defined by nodal values on a uniform grid."""

    kind: int

    def __init__(self, values):
        self.values = _checked_values(values, type(self).__name__)
        self.values.setflags(write=False)
        self.coefficients = np.ascontiguousarray(self._coefficients_from_values(self.values))
        self.coefficients.setflags(write=False)

    @abstractmethod
    def _coefficients_from_values(self, values: np.ndarray) -> np.ndarray:
        """Kernel coefficients for nodal radii ``values``."""

    @abstractmethod
    def options(self) -> dict:
        """Keyword options that rebuild this representation."""

    @property
    def n_nodes(self) -> int:
        return self.values.shape[0]

    @property
    def angles(self) -> np.ndarray:
        """Node angles [rad]."""
        return node_angles(self.n_nodes)

    def power_density(self, energy: np.ndarray, window: float) -> np.ndarray:
        """P_bar [W] per node from the collected energy per bin [J] over ``window`` [s].

        P_bar = 2 pi E / (d T_sim), d = 2 pi / n: a uniform dissipation P gives P_bar = P.
        """
        return self.n_nodes * np.asarray(energy) / window

    def with_values(self, values) -> "PeriodicSurface":
        return type(self)(values, **self.options())

    @property
    def n_lateral(self) -> int:
        """Lateral nodes (1 for a surface of the angle alone)."""
        return 1

    def radius(self, tau, lateral=0.0) -> np.ndarray:
        """r(tau, y) [m] at angles tau [rad] and lateral positions y [m] (broadcast)."""
        taus, laterals = np.broadcast_arrays(np.asarray(tau, dtype=np.float64), np.asarray(lateral, dtype=np.float64))
        shape = taus.shape
        out = kernels.surface_radius_many(
            self.kind, self.coefficients, np.ascontiguousarray(taus.ravel()), np.ascontiguousarray(laterals.ravel())
        )
        return out.reshape(shape) if shape else out[0]

    def __repr__(self) -> str:
        return f"{type(self).__name__}(n_nodes={self.n_nodes}, options={self.options()})"


class PeriodicSplineSurface(PeriodicSurface):
    """Interpolating periodic cubic B-spline (C2) through the nodal radii."""

    kind = kernels.PERIODIC_BSPLINE

    def _coefficients_from_values(self, values):
        # Interpolation: (c_{i-1} + 4 c_i + c_{i+1}) / 6 = u_i, a circulant system solved by FFT.
        n = values.shape[0]
        stencil = np.zeros(n)
        stencil[0], stencil[1], stencil[-1] = 4.0 / 6.0, 1.0 / 6.0, 1.0 / 6.0
        return np.fft.irfft(np.fft.rfft(values) / np.fft.rfft(stencil), n)

    def options(self):
        return {}


class TrigonometricSurface(PeriodicSurface):
    """Trigonometric polynomial of order N: the least-squares fit of the nodal radii.

    On a uniform grid the least-squares fit is the truncated discrete Fourier series, so
    an update of the nodal values acts on the Fourier coefficients linearly (paper sec. 4.3,
    Fig. 10-11, N = 10 as in Brommundt's work).
    """

    kind = kernels.TRIGONOMETRIC

    def __init__(self, values, order: int = 10):
        if not isinstance(order, (int, np.integer)) or order < 0:
            raise SurfaceError(f"TrigonometricSurface: order must be an integer >= 0, got {order!r}")
        self.order = int(order)
        n = np.asarray(values).shape[0] if np.ndim(values) == 1 else 0
        if n and 2 * self.order + 1 > n:
            raise SurfaceError(
                f"TrigonometricSurface: order {order} needs at least {2 * order + 1} nodes, got {n}"
            )
        super().__init__(values)

    def _coefficients_from_values(self, values):
        n = values.shape[0]
        spectrum = np.fft.rfft(values) / n
        coefficients = np.empty(2 * self.order + 1)
        coefficients[0] = spectrum[0].real
        for k in range(1, self.order + 1):
            # A cosine term at the Nyquist order is not doubled (it has no sine partner).
            scale = 1.0 if (n % 2 == 0 and k == n // 2) else 2.0
            coefficients[2 * k - 1] = scale * spectrum[k].real
            coefficients[2 * k] = -scale * spectrum[k].imag
        return coefficients

    def options(self):
        return {"order": self.order}


class TreadSurface(PeriodicSurface):
    """r(tau, y) on a wheel tread: ``values`` of shape (n_lateral, n_angle) [m].

    Row j is the radius on the circle at lateral position y_j = lateral_min + j
    lateral_spacing [m], a periodic cubic B-spline in tau; between rows Catmull-Rom (C1).
    ``patch_width`` [m] is the lateral extent of the contact patch over which the wear
    collector spreads the dissipated energy (paper sec. 2.2, Fig. 5 and 12, 15).
    """

    kind = kernels.TREAD

    def __init__(self, values, lateral_min: float = -0.02, lateral_spacing: float = 0.005,
                 patch_width: float = 0.01):
        array = np.asarray(values, dtype=np.float64)
        if array.ndim != 2:
            raise SurfaceError(f"TreadSurface: values must have shape (n_lateral, n_angle), got {array.shape}")
        for name, value in (("lateral_spacing", lateral_spacing), ("patch_width", patch_width)):
            if not (math.isfinite(value) and value > 0):
                raise SurfaceError(f"TreadSurface: {name} must be a positive length in m, got {value!r}")
        self.lateral_min = float(lateral_min)
        self.lateral_spacing = float(lateral_spacing)
        self.patch_width = float(patch_width)
        rows = [_checked_values(row, f"TreadSurface row {j}") for j, row in enumerate(array)]
        self.values = np.ascontiguousarray(np.array(rows))
        self.values.setflags(write=False)
        header = [self.values.shape[1], self.values.shape[0], self.lateral_min, self.lateral_spacing, self.patch_width]
        blocks = [PeriodicSplineSurface(row).coefficients for row in self.values]
        self.coefficients = np.ascontiguousarray(np.concatenate([np.array(header, dtype=np.float64)] + blocks))
        self.coefficients.setflags(write=False)

    def _coefficients_from_values(self, values):  # pragma: no cover - built in __init__
        raise NotImplementedError

    @property
    def n_nodes(self) -> int:
        return self.values.shape[1]

    @property
    def n_lateral(self) -> int:
        return self.values.shape[0]

    @property
    def lateral_positions(self) -> np.ndarray:
        """Lateral node positions y_j [m]."""
        return self.lateral_min + self.lateral_spacing * np.arange(self.n_lateral)

    def power_density(self, energy, window):
        """P_bar [W] per (lateral, angle) node: 2 pi E / (d T_sim) * w / dy.

        The factor w / dy (patch width over lateral spacing) makes a contact that stays
        at one lateral position give P_bar = P on the cells its patch covers.
        """
        scale = self.n_nodes * self.patch_width / self.lateral_spacing
        return (scale * np.asarray(energy) / window).reshape(self.values.shape)

    def options(self):
        return {"lateral_min": self.lateral_min, "lateral_spacing": self.lateral_spacing,
                "patch_width": self.patch_width}


SURFACE_CLASSES = {"bspline": PeriodicSplineSurface, "trigonometric": TrigonometricSurface, "tread": TreadSurface}


def make_surface(representation: str, values, **options) -> PeriodicSurface:
    """Build a surface by representation name ('bspline', 'trigonometric' or 'tread')."""
    try:
        cls = SURFACE_CLASSES[representation]
    except KeyError:
        allowed = ", ".join(sorted(SURFACE_CLASSES))
        raise SurfaceError(f"unknown surface representation {representation!r}; allowed: {allowed}") from None
    return cls(values, **options)
