"""Figures of a two-scale wear run, read from its results store only."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from railwear.analysis.orders import harmonic_amplitudes, migration_rate  # noqa: E402
from railwear.io.results import ResultsStore  # noqa: E402


def _save(fig, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path


def _decorate(ax, xlabel: str, ylabel: str, title: str, legend: bool = True) -> None:
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(alpha=0.3, which="both")
    if legend and ax.get_legend_handles_labels()[0]:
        ax.legend()


def _along_angle(ds, name: str) -> np.ndarray:
    """(step, angle) values of a surface field; on a tread, averaged over the lateral nodes."""
    values = ds[name].values
    return values.mean(axis=1) if "lateral" in ds[name].dims else values


def _nearest_rows(slow_time: np.ndarray, times) -> list[int]:
    rows = []
    for t in times:
        i = int(np.argmin(np.abs(slow_time - t)))
        if i not in rows:
            rows.append(i)
    return rows


def radius_change_map(ds, path: Path) -> Path:
    """Out-of-round radius r - mean(r) [um] vs angle and slow time (paper Fig. 13).

    The uniform part of the wear (the mean radius loss) is removed so the pattern shows;
    the mean loss at the last row is given in the title.
    """
    fig, ax = plt.subplots(figsize=(8, 4.5))
    radius = _along_angle(ds, "radius")
    change = (radius - radius.mean(axis=1, keepdims=True)) * 1e6
    mean_loss = (radius[-1].mean() - radius[0].mean()) * 1e6
    limit = np.nanmax(np.abs(change))
    mesh = ax.pcolormesh(
        np.degrees(ds["angle"].values), ds["slow_time"].values, change,
        shading="nearest", cmap="RdBu_r", vmin=-limit, vmax=limit,
    )
    fig.colorbar(mesh, ax=ax, label="out-of-round radius r - mean(r) [um]")
    ax.set_xlabel("surface angle tau [deg]")
    ax.set_ylabel("slow time T [1e6 s]")
    ax.set_title(_title(ds, f"radius deviation (mean radius change {mean_loss:.0f} um)"))
    return _save(fig, path)


def power_density_profiles(ds, path: Path, times=None) -> Path:
    """P_bar(tau) at chosen slow times (paper Fig. 10a)."""
    slow_time = ds["slow_time"].values
    valid = np.flatnonzero(np.isfinite(ds["mean_power"].values))
    if times is None:
        times = np.linspace(slow_time[valid[0]], slow_time[valid[-1]], 4)
    rows = [i for i in _nearest_rows(slow_time, times) if i in valid]
    fig, ax = plt.subplots(figsize=(8, 4.5))
    for i in rows:
        ax.plot(np.degrees(ds["angle"].values), _along_angle(ds, "mean_power_density")[i], lw=1.2,
                label=f"T = {slow_time[i]:.3g}")
    _decorate(ax, "surface angle tau [deg]", "mean power density P_bar [W]", _title(ds, "wear intensity"))
    return _save(fig, path)


def phase_portrait(ds, path: Path) -> Path:
    """Vertical phase portrait q2 vs dq2/dt of the first and last windows (paper Fig. 9)."""
    counts = np.sum(np.isfinite(ds["trace_time"].values), axis=1)
    with_trace = np.flatnonzero(counts > 0)
    fig, ax = plt.subplots(figsize=(6.5, 5))
    if with_trace.size:
        for i, style in ((with_trace[0], "-"), (with_trace[-1], "-")):
            q2 = ds["trace_displacement"].values[i]
            dq2 = ds["trace_velocity"].values[i]
            keep = np.isfinite(q2)
            ax.plot(q2[keep] * 1e3, dq2[keep], style, lw=0.6, label=f"T = {ds['slow_time'].values[i]:.3g}")
            if with_trace[0] == with_trace[-1]:
                break
    _decorate(ax, "centre height q2 [mm]", "vertical velocity dq2/dt [m/s]",
              _title(ds, "vertical phase portrait (last chunk of a window)"))
    return _save(fig, path)


def collection_convergence(ds, path: Path) -> Path:
    """Running means of P_bar during the first collection and the monitored change (Fig. 12 style)."""
    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4.5))
    if "first_running_means" in ds:
        means = ds["first_running_means"].values
        if means.ndim == 3:
            means = means.mean(axis=1)
        windows = ds["checks_window"].values[0]
        windows = windows[np.isfinite(windows)]
        picks = sorted({0, len(means) // 2, len(means) - 1})
        for j in picks:
            left.plot(np.degrees(ds["angle"].values), means[j], lw=1.0, label=f"window {windows[j]:.2f} s")
    _decorate(left, "surface angle tau [deg]", "running mean of P_bar [W]", "first collection: early, medium, final")
    for i in _nearest_rows(ds["slow_time"].values, [ds["slow_time"].values[0], ds["slow_time"].values[-1]]):
        w = ds["checks_window"].values[i]
        c = ds["checks_change"].values[i]
        keep = np.isfinite(w) & np.isfinite(c)
        if keep.any():
            right.semilogy(w[keep], c[keep], "o-", ms=3, label=f"T = {ds['slow_time'].values[i]:.3g}")
    _decorate(right, "collection window T_sim [s]", "relative change of the running mean",
              "monitor (stops below the tolerance after min_window)")
    return _save(fig, path)


def order_evolution(ds, path: Path) -> Path:
    """Amplitudes of the leading orders and the dominant order's phase vs slow time."""
    amplitudes, phases = harmonic_amplitudes(_along_angle(ds, "radius"))
    slow_time = ds["slow_time"].values
    last = amplitudes[-1, 1:]
    leading = 1 + np.argsort(last)[::-1][:4]
    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4.5))
    for k in sorted(leading):
        left.semilogy(slow_time, amplitudes[:, k] * 1e6, label=f"order {k}")
    _decorate(left, "slow time T [1e6 s]", "harmonic amplitude [um]", "leading orders of the radius")
    k = int(leading[0])
    right.plot(slow_time, np.unwrap(phases[:, k]) / k, "o-", ms=2)
    rate = migration_rate(slow_time, phases[:, k], k)
    direction = "against" if rate < 0 else "with"
    _decorate(right, "slow time T [1e6 s]", "crest position phi/k [rad]",
              f"order {k} crest: {np.degrees(rate):.3g} deg per unit T ({direction} rolling)", legend=False)
    return _save(fig, path)


def lateral_wear(ds, path: Path) -> Path:
    """Wear along the wheel axis (paper Fig. 15): depth vs lateral position, and its map."""
    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4.5))
    change = ds["radius_change"].values * 1e6  # (step, lateral, angle)
    lateral = ds["lateral"].values * 1e3
    for i in _nearest_rows(ds["slow_time"].values, np.linspace(0, ds["slow_time"].values[-1], 5))[1:]:
        left.plot(lateral, -change[i].mean(axis=1), "o-", ms=3, label=f"T = {ds['slow_time'].values[i]:.3g}")
    _decorate(left, "lateral position y on the tread [mm]", "mean wear depth [um]", "axial wear distribution")
    final = change[-1] - change[-1].mean()
    limit = np.max(np.abs(final))
    mesh = right.pcolormesh(np.degrees(ds["angle"].values), lateral, final, shading="nearest", cmap="RdBu_r",
                            vmin=-limit, vmax=limit)
    fig.colorbar(mesh, ax=right, label="radius change minus its mean [um]")
    right.set_xlabel("surface angle tau [deg]")
    right.set_ylabel("lateral position y [mm]")
    right.set_title(f"T = {ds['slow_time'].values[-1]:.3g}")
    return _save(fig, path)


def _title(ds, what: str) -> str:
    moment = ""
    for line in str(ds.attrs.get("config_toml", "")).splitlines():
        if line.startswith("moment"):
            moment = f", M = {line.split('=')[1].strip()} N m"
    return f"{what}{moment}"


def plot_run(directory, times=None) -> list[Path]:
    """Write all figures of the run in ``directory`` to ``directory/figures``."""
    directory = Path(directory)
    ds = ResultsStore(directory).open()
    out = directory / "figures"
    out.mkdir(parents=True, exist_ok=True)
    paths = [
        radius_change_map(ds, out / "radius_change_map.png"),
        power_density_profiles(ds, out / "mean_power_density.png", times),
        phase_portrait(ds, out / "phase_portrait.png"),
        collection_convergence(ds, out / "collection_convergence.png"),
        order_evolution(ds, out / "order_evolution.png"),
    ]
    if "lateral" in ds.dims:
        paths.append(lateral_wear(ds, out / "lateral_wear.png"))
    return paths
