"""The wheelset's adapter for the analysis commands (:mod:`railwear.analysis.commands`).

``railwear wheelset stability | simulate | bifurcation | curving`` are the shared commands
with :data:`WHEELSET`: the wheelset run config and model, the textbook reference of the
stability scan, the sweep of :mod:`railwear.analysis.bifurcation`, one curving row per radius
(:mod:`railwear.analysis.curving`) and the wheelset's figures.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

HELP = {
    "stability": (
        "Eigenvalues of the linearised centred run vs speed: linear critical speed (m/s), hunting frequency (Hz).\n\n"
        "Writes DIR/stability.csv (speed_m_s,max_real_part_1_s,frequency_hz), DIR/summary.json "
        "(linear_critical_speed_m_s, hunting_frequency_hz: null where stable over the range; the textbook "
        "reference's textbook_critical_speed_m_s) and DIR/root_locus.png."),
    "simulate": (
        "Time simulation of the wheelset: results.nc (lateral_displacement in m, yaw_angle in rad on time in s, "
        "contact positions, normal and creep forces, creepages, frictional power per contact, Y/Q; units in "
        "attrs), summary.json (the outcome, the config as run with the --set overrides) and figures.\n\n"
        "A run whose integration failed exits 4 (results.nc kept, no summary.json); one that covers no time "
        "exits 4 (results kept)."),
    "bifurcation": (
        "Limit-cycle amplitude vs speed from a large and a small disturbance (a Dask sweep, one task per speed).\n\n"
        "Writes DIR/bifurcation.csv (speed, amplitude in m from the large and from the small disturbance), "
        "DIR/summary.json (nonlinear_critical_speed_m_s: the lowest speed with a sustained limit cycle, null if "
        "none) and DIR/bifurcation.png. Runs off the contact tables or too short to classify exit 4 (results kept)."),
    "curving": (
        "Steady curving vs curve radius: lateral shift (m), angle of attack (rad), flange force (N), Y/Q, "
        "T-gamma (N) per wheel.\n\n"
        "Writes DIR/curving.csv (one row per radius, units in the column names), DIR/summary.json and "
        "DIR/curving.png. A radius not converged or off the contact tables exits 4 (results kept)."),
}


class WheelsetAnalyses:
    """What differs for the wheelset in the analysis commands (the protocol
    :class:`railwear.analysis.commands.Analyses`)."""

    name = "wheelset"
    example_config = "configs/wheelset_textbook.toml"
    config_help = 'wheelset config TOML (model.name = "wheelset"), e.g. configs/wheelset_textbook.toml'
    set_example = "wheelset.yaw_stiffness=2e6"
    max_speed = 200.0  # [m/s], as [simulation] speed
    disturbed = "the wheelset"
    default_radii = "250:5000:250"
    # the single wheelset's curving is a scan over radii at one speed into flange contact on purpose
    # (the default 250 ... 5000 m at the textbook's 60 m/s): no bound on the unbalanced acceleration
    curving_speed_bounded = False
    # a wheelset run stopped by an event (wheel unloading, Nadal, Y/Q, off the tables) is a result:
    # summary.json names the event and its time (docs/wheelset.md, the analyses)
    event_stop_not_valid = False
    help = HELP
    bifurcation_columns = ()
    bifurcation_entries: dict = {}

    # -- the run config and the model

    def check(self, data: dict, config: Path, command: str) -> None:
        """Nothing beyond the run config's own checks (a config of another model is named there)."""

    def run_config(self, data: dict, config: Path):
        from railwear.wheelset.config import build_wheelset_config

        return build_wheelset_config(data, source=str(config), base_directory=config.parent)

    def model(self, run_config, speed: float | None = None, events: bool | None = None):
        from railwear.wheelset.model import WheelsetModel

        return WheelsetModel(run_config, speed=speed, events=events)

    def record(self, config: Path, run_config, overrides: list[str]) -> dict:
        """What summary.json says the run was: the config file, the --set overrides as given, and
        the config as run (the overrides applied; TOML text, as stored in results.nc)."""
        return {"config_file": str(config), "overrides": list(overrides), "config": run_config.to_toml()}

    # -- simulate

    def initial_state(self, model, lateral: float) -> np.ndarray:
        y0 = model.initial_state()
        y0[0] = lateral
        return y0

    def simulation_figures(self, ds, model, directory: Path):
        from railwear.wheelset.figures import simulation_figures

        return simulation_figures(ds, model, directory)

    # -- stability

    def stability(self, model, result, speeds, amplitude: float, method: str):
        """The textbook reference (its critical speed and what it used) and the root locus with it."""
        from railwear.plots.wheelset import plot_root_locus

        reference, entries = textbook_reference(model, speeds, amplitude, method)
        if reference is not None:
            entries["textbook_critical_speed_m_s"] = reference.critical_speed
            entries["textbook_hunting_frequency_hz"] = reference.hunting_frequency
            if reference.critical_speed and result.critical_speed:
                entries["relative_difference_to_textbook"] = result.critical_speed / reference.critical_speed - 1.0
        return entries, lambda path, title: plot_root_locus(result, path, title=title, reference=reference)

    # -- bifurcation

    def sweep(self, model, speeds, settings=None, **kwargs):
        from railwear.analysis.bifurcation import run_bifurcation

        return run_bifurcation(model, speeds, settings, **kwargs)

    def plot_bifurcation(self, result, path: Path, title: str, linear_critical_speed):
        from railwear.plots.wheelset import plot_bifurcation

        return plot_bifurcation(result, path, title=title, linear_critical_speed=linear_critical_speed)

    # -- curving

    def curving(self, model, radii, *, cant: float, speed: float, progress=None):
        """One row per radius (:data:`railwear.analysis.curving.COLUMNS`): (columns, rows, summary,
        draw(path, title), [(radius, what is wrong) for every radius without a valid steady state])."""
        from railwear.analysis.curving import COLUMNS, steady_curving
        from railwear.plots.wheelset import plot_curving
        from railwear.wheelset.model import constant_curve

        curve = None if hasattr(model, "on_curve") else constant_curve
        result = steady_curving(model, radii, cant=cant, speed=speed, progress=progress, curve=curve)
        table = result.table()
        rows = [[float(table[c][i]) for c in COLUMNS] for i in range(len(radii))]
        summary = result.summary()
        return (COLUMNS, rows, summary, lambda path, title: plot_curving(table, path, title=title),
                [(bad["radius_m"], bad["problem"]) for bad in summary["invalid_radii"]])


def textbook_reference(model, speeds, amplitude: float, method: str) -> tuple[object, dict]:
    """The textbook scan of the model's coefficients (None if it has none) and what it used.

    Conical profiles: the config's conicity. Real profiles: the tables' conicity at the
    linearisation amplitude, by the same operation as the linearisation (harmonic: the
    describing function of dr(y); secant: EN 15302's equivalent conicity), with Kalker's
    f11, f22 at the centred static load (``model.textbook_coefficients()``).
    """
    from railwear.analysis.conicity import ConicityError, conicity_from_table, equivalent_conicity
    from railwear.analysis.stability import TextbookCoefficients, textbook_scan

    getter = getattr(model, "textbook_coefficients", None)
    if getter is None:
        return None, {}
    coefficients = dict(getter())
    info: dict = {}
    if not math.isfinite(float(coefficients.get("lambda", math.nan))):
        table = getattr(getattr(model, "surface", None), "dataset", None)
        if table is None:
            return None, {}
        try:
            info["equivalent_conicity_en15302"] = equivalent_conicity(table["y"].values, table["delta_r"].values,
                                                                      amplitude)
            info["equivalent_conicity_harmonic"] = conicity_from_table(table, amplitude, "harmonic")
        except (ConicityError, KeyError, ValueError):
            return None, {}
        key = "equivalent_conicity_harmonic" if method == "harmonic" else "equivalent_conicity_en15302"
        coefficients["lambda"] = info[key]
        info["textbook_conicity_from"] = key
    values = [float(coefficients[k]) for k in ("m", "I_z", "b", "r0", "lambda", "k_y", "k_psi", "f11", "f22")]
    if not all(math.isfinite(v) for v in values):
        return None, {}
    c = TextbookCoefficients.from_mapping(coefficients)
    info["textbook_coefficients"] = {"m": c.m, "I_z": c.I_z, "b": c.b, "r0": c.r0, "lambda": c.conicity,
                                     "k_y": c.k_y, "k_psi": c.k_psi, "f11": c.f11, "f22": c.f22, "c_y": c.c_y,
                                     "c_psi": c.c_psi}
    return textbook_scan(c, speeds, tolerance=1e-9), info


WHEELSET = WheelsetAnalyses()
