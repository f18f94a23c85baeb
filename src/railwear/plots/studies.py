"""Figures of the numerical studies (railwear.studies); PNG files, one function per figure."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def _save(fig, path: Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path


def plot_growth_spectrum(spectrum, path: Path, unsettled=None, resonance: float | None = None) -> Path:
    """Growth rate Re(lambda_n) and migration rate -Im(lambda_n)/n per order (linear spectrum)."""
    orders = spectrum.orders
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(8, 6.5), sharex=True)
    growth = spectrum.growth_rates
    top.axhline(0.0, color="k", lw=0.8)
    top.plot(orders, growth, "o-", color="C0", label=f"eps = {spectrum.settings.amplitude:.1e} m")
    top.plot(orders, spectrum.half_amplitude_rates.real, "x", color="C1", ms=8, label="eps / 2 (linearity check)")
    if unsettled is not None:
        top.plot(orders, unsettled.real, "s", mfc="none", color="C3", label="no warm-up, 4 s window")
    top.set_yscale("symlog", linthresh=0.1)
    top.set_ylabel("growth rate Re(lambda) [1 / (1e6 s)]")
    if resonance is not None:
        for ax in (top, bottom):
            ax.axvline(resonance, color="grey", ls="--", lw=1)
        top.text(resonance, top.get_ylim()[1], " contact resonance", va="top", color="grey", fontsize=8)
    unstable = orders[growth > 0]
    title = f"linear spectrum, M = {spectrum.moment:g} N m"
    if unstable.size:
        title += f": unstable order{'s' if unstable.size > 1 else ''} {', '.join(str(n) for n in unstable)}"
    else:
        title += ": no unstable order"
    top.set_title(title)
    top.legend(fontsize=8)
    top.grid(alpha=0.3, which="both")
    bottom.axhline(0.0, color="k", lw=0.8)
    bottom.plot(orders, np.degrees(spectrum.migration_rates), "o-", color="C0")
    if unsettled is not None:
        bottom.plot(orders, np.degrees(-unsettled.imag / orders), "s", mfc="none", color="C3")
    bottom.set_ylabel("migration [deg of wheel / (1e6 s)]\n< 0: against rolling")
    bottom.set_xlabel("order n (humps around the circumference)")
    bottom.set_xticks(orders)
    bottom.grid(alpha=0.3)
    return _save(fig, path)


def plot_polygonisation_map(points: list[dict], path: Path) -> Path:
    """Dominant order and its growth rate vs speed (left); growth rate per order and speed (right)."""
    speed = np.array([p["speed"] for p in points]) * 3.6
    fig, (left, right) = plt.subplots(1, 2, figsize=(12, 5))
    left.plot(speed, [p["dominant_order"] for p in points], "o-", color="C0", label="fastest-growing order")
    left.plot(speed, [p["resonance_order"] for p in points], "--", color="grey", label="contact resonance order")
    left.set_xlabel("speed [km/h]")
    left.set_ylabel("order n")
    left.grid(alpha=0.3)
    twin = left.twinx()
    twin.semilogy(speed, [max(p["growth_rate"], 1e-6) for p in points], "s:", color="C3", label="its growth rate")
    twin.set_ylabel("growth rate [1 / (1e6 s)]", color="C3")
    handles = left.get_legend_handles_labels()[0] + twin.get_legend_handles_labels()[0]
    left.legend(handles, [h.get_label() for h in handles], fontsize=8, loc="upper center",
                bbox_to_anchor=(0.5, -0.13), ncol=3)
    left.set_title("dominant polygon order against speed")
    max_order = max(max(p["orders"]) for p in points)
    grid = np.full((max_order, len(points)), np.nan)
    for j, p in enumerate(points):
        for n, g in zip(p["orders"], p["growth_rates"]):
            grid[n - 1, j] = g
    limit = np.nanmax(np.abs(grid))
    norm = matplotlib.colors.SymLogNorm(linthresh=0.05, vmin=-limit, vmax=limit)
    edges = np.concatenate([[speed[0] - (speed[1] - speed[0]) / 2], (speed[1:] + speed[:-1]) / 2,
                            [speed[-1] + (speed[-1] - speed[-2]) / 2]]) if len(speed) > 1 else [speed[0] - 1, speed[0] + 1]
    mesh = right.pcolormesh(edges, np.arange(0.5, max_order + 1), grid, cmap="RdBu_r", norm=norm)
    ticks = [t for t in (-100, -10, -1, -0.1, 0, 0.1, 1, 10, 100) if abs(t) <= limit]
    fig.colorbar(mesh, ax=right, ticks=ticks, format="%g", label="growth rate Re(lambda) [1 / (1e6 s)]; red: grows")
    right.plot(speed, [p["dominant_order"] for p in points], "k.", ms=8)
    right.plot(speed, [p["resonance_order"] for p in points], "k--", lw=1)
    right.set_xlabel("speed [km/h]")
    right.set_ylabel("order n")
    right.set_title("linear growth rate per order (dots: fastest)")
    return _save(fig, path)


def plot_fourier(tau, densities: dict, radius: dict, errors: dict, order: int, path: Path) -> Path:
    """P_bar with B-spline and order-N trigonometric radius, full and frozen F_N; the radius fit (Fig. 10-11)."""
    degrees = np.degrees(tau)
    fig, axes = plt.subplots(3, 1, figsize=(9, 10), sharex=True)
    titles = {"full": "(a) full model (vertical dynamics)", "frozen_normal_force": "(b) frozen normal force"}
    for ax, (variant, curves) in zip(axes, densities.items()):
        e = errors[variant]
        ax.plot(degrees, curves["reference"], color="k", lw=2.2, alpha=0.5, label="B-spline, n = 4096 (reference)")
        ax.plot(degrees, curves["bspline"], color="C0", lw=1.0,
                label=f"B-spline, n = {len(tau)}: L2 {e['bspline']['l2']:.1e} W, max {e['bspline']['max']:.1e} W")
        ax.plot(degrees, curves["trigonometric"], color="C3", lw=1.0,
                label=f"trigonometric N = {order}: L2 {e['trigonometric']['l2']:.2f} W, "
                      f"max {e['trigonometric']['max']:.2f} W ({100 * e['trigonometric']['max_relative']:.0f} % of range)")
        ax.set_ylabel("P_bar [W]")
        ax.set_title(titles.get(variant, variant))
        ax.legend(fontsize=8, loc="lower left")
        ax.grid(alpha=0.3)
    ax = axes[2]
    ax.plot(degrees, (radius["radius"] - 0.5) * 1e6, color="k", lw=1.6, label="trough radius (B-spline)")
    ax.plot(degrees, (radius["fitted"] - 0.5) * 1e6, color="C3", lw=1.0,
            label=f"trigonometric fit N = {order}: depth {radius['fitted_depth'] * 1e6:.0f} of {radius['depth'] * 1e6:.0f} um")
    ax.set_ylabel("r - R0 [um]")
    ax.set_title("(c) the radius and its Fourier approximation: ringing, missed depth")
    ax.set_xlabel("surface angle tau [deg]")
    ax.set_xticks(np.arange(0, 361, 45))
    ax.legend(fontsize=8, loc="lower left")
    ax.grid(alpha=0.3)
    return _save(fig, path)


def plot_collection_window(tau, results: dict, path: Path) -> Path:
    """Running means at three stages (Fig. 12), error vs window with the automatic windows, order-8 rate."""
    degrees = np.degrees(tau)
    fig = plt.figure(figsize=(12, 10.5))
    grid = fig.add_gridspec(2, 2)
    stages = fig.add_subplot(grid[0, :])
    polygon = results["polygon"]
    windows = polygon["windows"]
    for label, target, color in (("(a) early", windows[0], "C3"), ("(b) medium", 1.0, "C1"), ("(c) final", windows[-1], "C0")):
        j = int(np.argmin(np.abs(windows - target)))
        stages.plot(degrees, polygon["means"][j], color=color, lw=1.0,
                    label=f"{label}: window {windows[j]:.2f} s, max error {100 * polygon['max_relative'][j]:.1f} % of range")
    stages.plot(degrees, polygon["reference"], "k--", lw=1.0, label="reference (60 s warm-up, 200 s window)")
    stages.set_xlabel("surface angle tau [deg]")
    stages.set_ylabel("running mean of P_bar [W]")
    stages.set_title("stages of the wear collection, order-8 polygon (32 um), no warm-up")
    stages.set_xticks(np.arange(0, 361, 45))
    stages.legend(fontsize=8, loc="lower right")
    stages.grid(alpha=0.3)
    errors = fig.add_subplot(grid[1, 0])
    markers = ["o", "s", "^", "D"]
    for (name, r), color in zip(results.items(), ("C0", "C3")):
        errors.loglog(r["windows"], 100 * r["max_relative"], color=color, lw=1.0, label=f"{name}: fixed windows")
        for (auto, a), marker in zip(r["automatic"].items(), markers):
            errors.loglog(a["window"], 100 * a["max_relative"], marker, color=color, ms=7, mfc="none",
                          label=f"{name}: automatic, {auto}")
    errors.set_xlabel("window T_sim [s]")
    errors.set_ylabel("max error of P_bar [% of its range]")
    errors.set_title("fixed windows vs the automatic window")
    errors.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2)
    errors.grid(alpha=0.3, which="both")
    rate = fig.add_subplot(grid[1, 1])
    rates = polygon["mode_rates"]
    rate.semilogx(windows, rates.real, color="C0", label="growth Re")
    rate.semilogx(windows, rates.imag, color="C2", label="phase rate Im")
    rate.axhline(polygon["reference_mode_rate"].real, color="C0", ls="--", lw=0.8)
    rate.axhline(polygon["reference_mode_rate"].imag, color="C2", ls="--", lw=0.8)
    rate.set_xlabel("window T_sim [s]")
    rate.set_ylabel("apparent order-8 rate [1 / (1e6 s)]")
    rate.set_title("what the outer loop sees (dashed: reference)")
    rate.legend(fontsize=8)
    rate.grid(alpha=0.3, which="both")
    return _save(fig, path)


def plot_high_speed(results: list[dict], path: Path) -> Path:
    """Radius deviation vs angle and slow time per case (paper Fig. 13) and the dominant amplitude."""
    from railwear.surfaces.periodic import node_angles

    fig, axes = plt.subplots(2, 2, figsize=(12, 9))
    shown = [r for r in results if r["name"] in ("base", "high", "high_default_step")]
    for ax, r in zip(axes.flat, shown):
        radius = r["radius"]
        change = (radius - radius.mean(axis=1, keepdims=True)) * 1e6
        limit = np.nanmax(np.abs(change))
        degrees = np.degrees(node_angles(radius.shape[1]))
        mesh = ax.pcolormesh(degrees, r["slow_time"], change, shading="nearest", cmap="RdBu_r", vmin=-limit, vmax=limit)
        fig.colorbar(mesh, ax=ax, label="r - mean(r) [um]")
        life = r["life"]
        life_text = f"life {life:.3g}" if np.isfinite(life) else "no lift-off"
        ax.set_title(f"M = {r['moment']:g} N m, Heun dT = {r['step']:g}: order {int(r['dominant_order'][-1])}, {life_text}",
                     fontsize=10)
        ax.set_xlabel("surface angle tau [deg]")
        ax.set_ylabel("slow time T [1e6 s]")
        ax.set_xticks(np.arange(0, 361, 90))
    ax = axes.flat[3]
    for r, style in zip(results, ("o-", "s-", "x--", "^-", "+:")):
        step = "adaptive" if r.get("scheme") == "adaptive" else f"Heun dT = {r['step']:g}"
        ax.semilogy(r["slow_time"], r["dominant_amplitude"] * 1e6, style, ms=3, lw=1,
                    label=f"M = {r['moment']:g}, {step}: life {r['life']:.3g}")
    ax.set_xlabel("slow time T [1e6 s]")
    ax.set_ylabel("dominant harmonic amplitude [um]")
    ax.set_title("growth to lift-off")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3, which="both")
    return _save(fig, path)


def plot_random_ground(tau, result: dict, settings, path: Path) -> Path:
    """Ideal track's P_bar and running means on random ground (Fig. 14); difference vs window per seed."""
    degrees = np.degrees(tau)
    fig = plt.figure(figsize=(14, 7))
    grid = fig.add_gridspec(2, 2, width_ratios=[1.3, 1], height_ratios=[1.3, 1])
    top, bottom, right = fig.add_subplot(grid[0, 0]), fig.add_subplot(grid[1, 0]), fig.add_subplot(grid[:, 1])
    case = result["cases"][0]
    top.plot(degrees, result["ideal"], "k-", lw=1.8, label="ideal track")
    for w, mean, style in zip(case["windows"], case["means"], (":", "--", "-.")):
        top.plot(degrees, mean, style, lw=1.0, label=f"random ground, mean over {w:.3g} s")
        bottom.plot(degrees, (mean - result["ideal"]) * 1e3, style, lw=1.0, label=f"{w:.3g} s")
    top.set_ylabel("P_bar [W]")
    top.set_title(f"trough wheel, ground std {settings.irregularity * 1e6:g} um (seed {case['seed']})")
    top.legend(fontsize=8, loc="lower left")
    bottom.set_ylabel("mean on random ground - ideal [mW]")
    bottom.set_xlabel("surface angle tau [deg]")
    bottom.legend(fontsize=8, ncol=3)
    for ax in (top, bottom):
        ax.set_xticks(np.arange(0, 361, 45))
        ax.grid(alpha=0.3)
    for c in result["cases"]:
        beat = c["lines"][0]
        label = f"seed {c['seed']}"
        if beat["beat_time"] > max(settings.windows):
            label += f": line locked to order {beat['order']} (beat {beat['beat_time']:.0f} s)"
        elif c["resonance_gap"] < 0.5:
            label += f": line {c['resonance_gap']:.2f} Hz from the contact resonance"
        right.loglog(c["windows"], c["rms_difference"], "o-", lw=0.8, ms=4, label=label)
    windows = np.array(result["cases"][0]["windows"])
    right.loglog(windows, result["median"], "k-", lw=2.5, label="median over seeds")
    right.loglog(windows, result["median"][0] * np.sqrt(windows[0] / windows), "k:", lw=1, label="~ 1 / sqrt(window)")
    right.set_xlabel("rolling time (window) [s]")
    right.set_ylabel("RMS difference from the ideal track's P_bar [W]")
    right.set_title("the averaging effect")
    right.legend(fontsize=7, loc="lower left")
    right.grid(alpha=0.3, which="both")
    return _save(fig, path)
