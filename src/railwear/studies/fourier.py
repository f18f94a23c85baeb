"""Fourier study (paper sec. 4.3, Fig. 10-11): a trigonometric radius of order N = 10 fails.

The benchmark's trough wheel is given to one wear collection three times: as an interpolating
cubic B-spline on the standard grid (n = 1024), as the least-squares trigonometric polynomial
of order N = 10 (21 coefficients, Brommundt's choice) on the same grid, and as a B-spline on a
fine grid (n = 4096, the reference). P_bar of each is compared with the reference (L2 and max
error, and the extrema), for the full model and for the variant with the normal force frozen
at -(F_G + m g) (Fig. 11). The radius of order 10 itself rings and misses the trough's depth
(Fig. 10c); that is reported too.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from railwear.studies.common import FixedWindow, StudyError, collect, relative_errors, trough_values, write_csv, write_json
from railwear.surfaces.periodic import TrigonometricSurface, node_angles

VARIANTS = {"full": False, "frozen_normal_force": True}


@dataclass(frozen=True)
class FourierSettings:
    nodes: int = 1024
    reference_nodes: int = 4096
    order: int = 10
    window: FixedWindow = FixedWindow(warmup=30.0, window=40.0)

    def __post_init__(self):
        if self.reference_nodes % self.nodes:
            raise StudyError(f"reference_nodes ({self.reference_nodes}) must be a multiple of nodes ({self.nodes})")


def local_extrema(values: np.ndarray, prominence: float) -> tuple[np.ndarray, np.ndarray]:
    """Indices of the periodic local maxima and minima of ``values`` that stand out by ``prominence``.

    A maximum counts when the curve falls by at least ``prominence`` on both sides before it
    rises above the maximum again (a simple periodic prominence test).
    """
    values = np.asarray(values, dtype=np.float64)
    n = values.shape[0]

    def peaks(v):
        found = []
        candidates = np.flatnonzero((v >= np.roll(v, 1)) & (v > np.roll(v, -1)))
        for i in candidates:
            order = np.roll(v, -i)  # v[i], v[i+1], ...
            right = order[1:]
            left = order[::-1][:-1]  # v[i-1], v[i-2], ...
            ok = True
            for side in (right, left):
                higher = np.flatnonzero(side > v[i])
                stop = higher[0] if higher.size else n - 1
                if v[i] - np.min(side[: max(stop, 1)]) < prominence:
                    ok = False
                    break
            if ok:
                found.append(int(i))
        return np.array(found, dtype=int)

    return peaks(values), peaks(-values)


def power_densities(settings: FourierSettings = FourierSettings()) -> dict:
    """P_bar [W] on the coarse grid for each variant and representation (reference subsampled)."""
    step = settings.reference_nodes // settings.nodes
    coarse = trough_values(settings.nodes)
    fine = trough_values(settings.reference_nodes)
    window = settings.window.settings()
    results = {}
    for variant, frozen in VARIANTS.items():
        reference = collect(fine, frozen_normal_force=frozen, settings=window)
        spline = collect(coarse, frozen_normal_force=frozen, settings=window)
        trig = collect(coarse, frozen_normal_force=frozen, representation="trigonometric", order=settings.order,
                       settings=window)
        for name, result in (("reference", reference), ("bspline", spline), ("trigonometric", trig)):
            if result.lift_off:
                raise StudyError(f"Fourier study: lift-off in the {variant} / {name} collection")
        results[variant] = {
            # Bin i of the fine grid is centred on the coarse node i / step (same angle).
            "reference": reference.mean_power_density[::step],
            "bspline": spline.mean_power_density,
            "trigonometric": trig.mean_power_density,
        }
    return results


def fourier_errors(densities: dict, prominence_fraction: float = 0.02) -> dict:
    """Per variant and representation: L2/max errors against the reference, extrema and their count."""
    table = {}
    for variant, curves in densities.items():
        reference = curves["reference"]
        prominence = prominence_fraction * np.ptp(reference)
        ref_max, ref_min = local_extrema(reference, prominence)
        table[variant] = {}
        for name in ("bspline", "trigonometric"):
            values = curves[name]
            maxima, minima = local_extrema(values, prominence)
            table[variant][name] = {
                **relative_errors(values, reference),
                "peak_error": float(np.max(values) - np.max(reference)),
                "trough_error": float(np.min(values) - np.min(reference)),
                "maxima": int(maxima.size),
                "minima": int(minima.size),
                "reference_maxima": int(ref_max.size),
                "reference_minima": int(ref_min.size),
            }
    full, frozen = densities["full"]["reference"], densities["frozen_normal_force"]["reference"]
    table["frozen_vs_full"] = relative_errors(frozen, full)
    return table


def radius_approximation(settings: FourierSettings = FourierSettings()) -> dict:
    """The trough radius and its order-N trigonometric fit on the grid; errors [m] (Fig. 10c)."""
    values = trough_values(settings.nodes)
    fitted = TrigonometricSurface(values, order=settings.order).radius(node_angles(settings.nodes))
    return {"radius": values, "fitted": fitted, **relative_errors(fitted, values),
            "depth": float(values.max() - values.min()), "fitted_depth": float(fitted.max() - fitted.min())}


def run_study(out: Path, settings: FourierSettings = FourierSettings()) -> list[Path]:
    """Write fourier_power.csv, fourier_errors.csv, summary.json and fourier.png into ``out``."""
    from railwear.plots.studies import plot_fourier

    out = Path(out)
    densities = power_densities(settings)
    errors = fourier_errors(densities)
    radius = radius_approximation(settings)
    tau = node_angles(settings.nodes)
    header = ["angle"] + [f"{v}_{r}" for v in densities for r in ("reference", "bspline", "trigonometric")]
    columns = [tau] + [densities[v][r] for v in densities for r in ("reference", "bspline", "trigonometric")]
    paths = [write_csv(out / "fourier_power.csv", header + ["radius", "radius_order_n"],
                       zip(*columns, radius["radius"], radius["fitted"]))]
    rows = [[v, r, e["l2"], e["max"], e["l2_relative"], e["max_relative"], e["peak_error"], e["trough_error"],
             e["maxima"], e["minima"], e["reference_maxima"], e["reference_minima"]]
            for v in VARIANTS for r, e in errors[v].items()]
    paths.append(write_csv(out / "fourier_errors.csv",
                           ["variant", "representation", "l2_W", "max_W", "l2_per_range", "max_per_range",
                            "peak_error_W", "trough_error_W", "maxima", "minima", "reference_maxima",
                            "reference_minima"], rows))
    paths.append(write_json(out / "summary.json", {
        "errors": errors, "order": settings.order, "nodes": settings.nodes, "reference_nodes": settings.reference_nodes,
        "window": vars(settings.window),
        "radius_fit": {k: radius[k] for k in ("l2", "max", "depth", "fitted_depth")},
    }))
    paths.append(plot_fourier(tau, densities, radius, errors, settings.order, out / "fourier.png"))
    return paths
