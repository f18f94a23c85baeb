"""The vehicle's adapter for the analysis commands (:mod:`railwear.analysis.commands`).

``railwear vehicle stability | simulate | bifurcation | curving`` are the shared commands
with :data:`VEHICLE`: a vehicle config (``model.name = "vehicle"``) and its model, the body
the critical mode moves most (:func:`railwear.vehicle.analysis.critical_mode`), the sweep
that shifts every wheelset and measures the leading one
(:func:`railwear.vehicle.analysis.run_vehicle_bifurcation`), one curving row per radius and
wheelset (:func:`railwear.vehicle.curving.vehicle_curving`) and the vehicle's figures.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

HELP = {
    "stability": (
        "Eigenvalues of the linearised centred run vs speed: linear critical speed (m/s), hunting frequency (Hz), "
        "the body the critical mode moves most.\n\n"
        "Writes DIR/stability.csv (speed_m_s, max_real_part_1_s, frequency_hz), DIR/summary.json "
        "(linear_critical_speed_m_s, hunting_frequency_hz, critical_mode_body: null where stable over the range) "
        "and DIR/root_locus.png. Eigenvalues with |lambda| < 1e-6 1/s (neutral) are left out."),
    "simulate": (
        "Time simulation of the vehicle: results.nc and figures.\n\n"
        "DIR/results.nc has lateral_displacement (m) and yaw_angle (rad) on (time, wheelset; 1 = leading), every "
        "frame's and the body's states, and every record of every contact (units in attrs); DIR/summary.json the "
        "outcome and the config as run; DIR/figures/time_series.png and leading_wheelset_forces.png. A run that "
        "fails, stops on an event or covers no time exits 4 (results kept)."),
    "bifurcation": (
        "Limit-cycle amplitude of the leading wheelset vs speed from a large and a small disturbance of every "
        "wheelset.\n\n"
        "Serially (--workers 0) or on Dask, one task per speed. Writes DIR/bifurcation.csv (speed, amplitudes in m, "
        "states), DIR/summary.json (nonlinear_critical_speed_m_s: the lowest speed with a sustained limit cycle, "
        "null if none) and DIR/bifurcation.png. Runs off the contact tables or too short to classify exit 4 "
        "(results kept)."),
    "curving": (
        "Steady curving of every wheelset vs curve radius: lateral shift (m), angle of attack (rad), flange force "
        "(N), Y, Q (N), Y/Q, T-gamma (N).\n\n"
        "Writes DIR/curving.csv (one row per radius and wheelset, 1 = leading; units in the column names), "
        "DIR/summary.json (the checks: lateral force balance, load transfer) and DIR/curving.png. A radius not "
        "converged or off the contact tables exits 4 (results kept)."),
}

NEUTRAL = 1e-6  # [1/s] eigenvalues below this modulus are the neutral ones, left out of the scan


class VehicleAnalyses:
    """What differs for the vehicle in the analysis commands (the protocol
    :class:`railwear.analysis.commands.Analyses`)."""

    name = "vehicle"
    example_config = "configs/vehicle_textbook.toml"
    config_help = 'vehicle config TOML (model.name = "vehicle"), e.g. configs/vehicle_textbook.toml'
    set_example = "primary.yaw_stiffness=2e7"
    max_speed = 150.0  # [m/s] = 540 km/h: beyond any rail vehicle in service (the record run is 159.7 m/s)
    disturbed = "every wheelset"
    default_radii = None  # --radius is required
    # a radius and speed beyond the unbalanced-acceleration bound (track.curves, EN 13803) is a
    # mistake (km/h given as m/s), refused before the solver runs
    curving_speed_bounded = True
    # a vehicle run stopped by an event is short of the duration asked for: exit 4, results kept
    event_stop_not_valid = True
    help = HELP
    bifurcation_columns = (("max_abs_lateral_large_m", "large", "max_abs_lateral"),
                           ("max_abs_lateral_small_m", "small", "max_abs_lateral"))
    bifurcation_entries = {"measured": "leading wheelset's lateral displacement; every wheelset starts shifted by "
                                       "the disturbance"}

    # -- the run config and the model

    def check(self, data: dict, config: Path, command: str) -> None:
        """A vehicle config: ``model.name = "vehicle"`` (ConfigError naming what it is instead)."""
        from railwear.io.config import ConfigError

        section = data.get("model", {})
        # as io.config.config_class_for: a config without [model] name is the disk model's
        name = section.get("name", None) if isinstance(section, dict) else section
        if name != "vehicle":
            given = f"model.name = {name!r}" if name is not None else "model.name is not set (a disk config)"
            other = f" (use 'railwear {name} {command}' for it)" if name == "wheelset" else ""
            raise ConfigError(f"{config}: {given}: the vehicle commands take a vehicle config "
                              f"(model.name = \"vehicle\", e.g. configs/vehicle_textbook.toml){other}")

    def run_config(self, data: dict, config: Path):
        from railwear.vehicle.config import build_vehicle_config

        return build_vehicle_config(data, source=str(config), base_directory=config.parent)

    def model(self, run_config, speed: float | None = None, events: bool | None = None):
        from railwear.vehicle.model import VehicleModel

        return VehicleModel(run_config, speed=speed, events=events)

    def record(self, config: Path, run_config, overrides: list[str]) -> dict:
        """The config as run, for every summary.json."""
        return {"config": str(config), "config_file": str(config), "config_toml": run_config.to_toml(),
                "overrides": list(overrides), "model": "vehicle", "bogies": run_config.vehicle.bogies,
                "wheelsets": run_config.n_wheelsets}

    # -- simulate

    def initial_state(self, model, lateral: float) -> np.ndarray:
        """Every wheelset shifted by ``lateral`` [m], the frames and the body centred."""
        y0 = np.array(model.centred_state(), dtype=float)
        for i in range(model.n_wheelsets):
            y0[model.index(f"wheelset{i + 1}_y")] += lateral
        return y0

    def simulation_figures(self, ds, model, directory: Path):
        from railwear.plots.vehicle import simulation_figures

        return simulation_figures(ds, directory)

    # -- stability

    def stability(self, model, result, speeds, amplitude: float, method: str):
        """The critical mode (its eigenvalue, the body it moves most, every body's relative
        amplitude) and the root locus marking it."""
        from railwear.plots.vehicle import plot_root_locus
        from railwear.vehicle.analysis import critical_mode

        entries: dict = {"critical_mode_body": None}
        if result.critical_speed is not None:
            entries.update(critical_mode(model, result.critical_speed, amplitude, method))
        entries["neutral_eigenvalues_excluded_below_1_s"] = NEUTRAL
        entries["units"] = {"critical_mode_amplitudes": "1 (relative to the largest)"}
        root = entries.get("critical_mode_eigenvalue_1_s")

        def draw(path, title):
            return plot_root_locus(result, path, title=title, critical_root=complex(*root) if root else None,
                                   body=entries["critical_mode_body"])

        return entries, draw

    # -- bifurcation

    def sweep(self, model, speeds, settings=None, **kwargs):
        from railwear.vehicle.analysis import run_vehicle_bifurcation

        return run_vehicle_bifurcation(model, speeds, settings, **kwargs)

    def plot_bifurcation(self, result, path: Path, title: str, linear_critical_speed):
        from railwear.plots.vehicle import plot_bifurcation

        return plot_bifurcation(result, path, title=title, linear_critical_speed=linear_critical_speed)

    # -- curving

    def curving(self, model, radii, *, cant: float, speed: float, progress=None):
        """One row per radius and wheelset (:data:`railwear.vehicle.curving.WHEELSET_COLUMNS`) and
        the checks (lateral force balance, load transfer): as the wheelset adapter's."""
        from railwear.plots.vehicle import plot_curving
        from railwear.vehicle.curving import WHEELSET_COLUMNS, vehicle_curving

        result = vehicle_curving(model, radii, cant=cant, speed=speed, progress=progress)
        rows = [[row[c] for c in WHEELSET_COLUMNS] for row in result.rows]
        summary = result.summary()
        summary.update({"speed_m_s": speed, "cant_m": cant,
                        "columns": "wheelset 1 = leading; lateral_shift_m outwards +; yaw_angle_rad = angle of "
                                   "attack (to the local tangent, outwards +); forces in N; converged, off_table "
                                   "as 1/0"})
        invalid = []
        for r in sorted({row["radius_m"] for row in result.rows}):
            mine = [row for row in result.rows if row["radius_m"] == r]
            if any(row["off_table"] for row in mine):
                invalid.append((r, "off the contact tables"))
            elif not all(row["converged"] for row in mine):
                invalid.append((r, f"not converged (residual {max(row['residual'] for row in mine):.3g})"))
        return (WHEELSET_COLUMNS, rows, summary, lambda path, title: plot_curving(result.rows, path, title=title),
                invalid)


VEHICLE = VehicleAnalyses()
