"""Figures of the lateral study: collection stages on the tread (Fig. 12), axial wear (Fig. 15)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def plot_collection_stages(stages: dict, grid, path: Path) -> Path:
    """Running means of P_bar(tau, y) early, medium and final, and their distance from the final one."""
    windows, means, errors = stages["windows"], stages["means"], stages["errors"]
    picks = [0, max(1, len(windows) // 8), len(windows) - 1]
    fig, axes = plt.subplots(1, 4, figsize=(16, 4), gridspec_kw={"width_ratios": [1, 1, 1, 1.2]})
    angles = np.degrees(np.linspace(0, 2 * np.pi, means.shape[2], endpoint=False))
    lateral = grid.laterals * 1e3
    final_scale = np.max(means[picks[-1]])
    for ax, j, label in zip(axes[:3], picks, ("(a) early", "(b) medium", "(c) final")):
        # The early stage needs its own scale (as in the paper's Fig. 12 a).
        vmax = np.max(means[j]) if j == picks[0] else final_scale
        mesh = ax.pcolormesh(angles, lateral, means[j], shading="nearest", cmap="viridis", vmin=0, vmax=vmax)
        fig.colorbar(mesh, ax=ax, label="P_bar [W]")
        ax.set_title(f"{label}: window {windows[j]:.2f} s")
        ax.set_xlabel("surface angle tau [deg]")
        ax.set_ylabel("lateral position y [mm]")
    axes[3].semilogy(windows, np.maximum(errors, 1e-6), "o-", ms=2)
    axes[3].axvline(stages["lateral_period"], color="0.5", ls="--", label="one lateral period")
    axes[3].set_xlabel("collection window [s]")
    axes[3].set_ylabel("relative L2 distance from the final mean")
    axes[3].set_title("undamped q4 (eq. 24)")
    axes[3].grid(alpha=0.3, which="both")
    axes[3].legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def plot_axial_distributions(axial: list[dict], path: Path) -> Path:
    """Mean P_bar along the wheel axis for each lateral damping (Fig. 15)."""
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for case in axial:
        ax.plot(case["laterals"] * 1e3, case["profile"], "o-", ms=3,
                label=f"d4 = {case['damping']:g} N s/m (width {case['width'] * 1e3:.1f} mm)")
    ax.set_xlabel("lateral position y on the tread [mm]")
    ax.set_ylabel("mean P_bar over the circumference [W]")
    ax.set_title("random lateral pulses, 3000 N (eq. 25): wear along the axis")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path
