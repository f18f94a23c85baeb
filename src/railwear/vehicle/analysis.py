"""Model-level helpers of the ``railwear vehicle`` analyses: the critical mode's body, the hunting sweep.

* :func:`critical_mode` -- which body the critical (hunting) mode moves most. The eigenvector
  of the crossing eigenvalue at the linear critical speed is split into each body's
  displacement components; each is turned into a length [m]: a lateral displacement as it is,
  a yaw angle times a length -- a wheelset's ``b`` (contact half distance: the longitudinal
  motion of its contact points), a bogie frame's semi-wheelbase ``a`` (the lateral motion of
  its axle positions; ``b`` if a = 0), the car body's bogie semi-spacing ``l`` (the lateral
  motion at the pivots) -- and a roll angle times that body's centre-of-gravity height. A
  body's amplitude is the root sum of squares of its lengths; the amplitudes are given
  relative to the largest (1 = the body the mode moves most).
* :func:`vehicle_speed_case` and :func:`run_vehicle_bifurcation` -- the bifurcation sweep of
  :mod:`railwear.analysis.bifurcation` for a vehicle: every wheelset starts shifted by the
  disturbance, and the amplitude measured is the leading wheelset's lateral displacement.
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict

import numpy as np

from railwear.analysis.bifurcation import BifurcationSettings, _collect, measure
from railwear.analysis.stability import NEUTRAL, dominant_eigenvalue, model_matrix

YAW_LENGTHS = {"wheelset": "contact half distance b", "bogie": "semi-wheelbase a (b if a = 0)",
               "body": "bogie semi-spacing l"}


def body_lengths(model) -> dict:
    """{body: (yaw length [m], roll length [m])}, bodies in the order of the state."""
    c = model.config
    out = {}
    for i in range(model.n_wheelsets):
        out[f"wheelset{i + 1}"] = (c.wheelset.contact_half_distance, c.wheelset.nominal_radius)
    a = c.bogie.semi_wheelbase if c.bogie.semi_wheelbase > 0 else c.wheelset.contact_half_distance
    for j in range(c.vehicle.bogies):
        out[f"bogie{j + 1}"] = (a, c.bogie.height)
    if c.vehicle.bogies == 2:
        out["body"] = (c.car_body.bogie_semi_spacing, c.car_body.height)
    if c.track_flexibility.lateral:  # the track under each wheelset: a lateral displacement only
        for i in range(model.n_wheelsets):
            out[f"track{i + 1}"] = (0.0, 0.0)
    return out


def mode_amplitudes(model, vector: np.ndarray) -> dict:
    """{body: amplitude [m]} of an eigenvector's displacement part (see the module docstring)."""
    n_q = model.layout["n_q"]
    v = np.abs(np.asarray(vector)[:n_q])
    lengths = body_lengths(model)
    amplitude = {body: 0.0 for body in lengths}
    for k, name in enumerate(model.state_names[:n_q]):
        body, dof = name.rsplit("_", 1)
        yaw, roll = lengths[body]
        scale = {"y": 1.0, "psi": yaw, "roll": roll}[dof]
        amplitude[body] += (scale * v[k]) ** 2
    return {body: math.sqrt(value) for body, value in amplitude.items()}


def critical_mode(model, speed: float, amplitude: float, method: str = "secant") -> dict:
    """The mode of the eigenvalue with the largest real part (|lambda| > NEUTRAL) at ``speed`` [m/s]:
    its body amplitudes relative to the largest and the body it moves most."""
    a = model_matrix(model.with_speed(float(speed)), amplitude, method)
    values, vectors = np.linalg.eig(a)
    target = dominant_eigenvalue(values, NEUTRAL)
    k = int(np.argmin(np.abs(values - target)))
    amplitudes = mode_amplitudes(model, vectors[:, k])
    largest = max(amplitudes.values())
    relative = {body: (value / largest if largest > 0 else 0.0) for body, value in amplitudes.items()}
    return {"critical_mode_body": max(relative, key=relative.get),
            "critical_mode_amplitudes": relative,
            "critical_mode_eigenvalue_1_s": [float(values[k].real), float(abs(values[k].imag))],
            "critical_mode_scales": {"lateral": "m", "yaw": "rad times " + "; ".join(
                f"{kind}: {text}" for kind, text in YAW_LENGTHS.items()), "roll": "rad times the body's "
                "centre-of-gravity height"}}


# ---------------------------------------------------------------------------------------
# the hunting sweep of a vehicle


def _shifted(model, disturbance: float) -> np.ndarray:
    y0 = np.array(model.centred_state(), dtype=float)
    for i in range(model.n_wheelsets):
        y0[model.index(f"wheelset{i + 1}_y")] += disturbance
    return y0


def run_one(model, disturbance: float, settings: BifurcationSettings) -> dict:
    """One run from every wheelset shifted by ``disturbance`` [m]; the leading wheelset's amplitude
    and its state: decayed, decaying, sustained, growing, stopped (short of the duration) or
    off_table (the kernel's off-table event: the run left the contact tables)."""
    ds = model.simulate(settings.duration, _shifted(model, disturbance), settings.output_step)
    lead = ds["lateral_displacement"].sel(wheelset=1).values
    m = measure(ds["time"].values, lead, settings)
    m["complete"] = bool(m["simulated"] >= 0.99 * settings.duration - settings.output_step)
    m["max_abs_lateral"] = float(np.nanmax(np.abs(lead))) if np.any(np.isfinite(lead)) else math.nan
    m["outcome"] = str(ds.attrs.get("outcome", ""))
    m["event"] = str(ds.attrs.get("event_name", ""))
    if m["event"] == "off_table":
        m["state"] = "off_table"
    elif not m["complete"] or not math.isfinite(m["amplitude"]):
        m["state"] = "stopped"
    elif m["amplitude"] < settings.threshold:
        m["state"] = "decayed"
        m["amplitude"] = 0.0
    elif m["ratio"] > 1.0 / settings.sustained:
        m["state"] = "growing"
    elif m["ratio"] >= settings.sustained:
        m["state"] = "sustained"
    else:
        m["state"] = "decaying"
    return m


def vehicle_speed_case(case) -> dict:
    """One speed of the sweep, a pure function of ``case`` = (model, speed [m/s], settings dict)."""
    model, speed, settings = case
    settings = BifurcationSettings(**settings)
    started = time.perf_counter()
    at_speed = model.with_speed(float(speed)).with_events(False)  # hunting touches the flanges
    large = run_one(at_speed, settings.large_disturbance, settings)
    small = run_one(at_speed, settings.small_disturbance, settings)
    return {"speed": float(speed), "large": large, "small": small, "wall_time": time.perf_counter() - started}


def run_vehicle_bifurcation(model, speeds, settings: BifurcationSettings | None = None, *, mapper=None,
                            model_ref=None, workers: int = 0):
    """The sweep (a :class:`railwear.analysis.bifurcation.BifurcationResult`): ``mapper(function,
    cases)`` distributes the speeds (default: serially here); ``model_ref`` is what the cases
    carry instead of the model (e.g. a Dask future)."""
    settings = settings or BifurcationSettings()
    speeds = np.asarray(speeds, dtype=float)
    started = time.perf_counter()
    work = [(model if model_ref is None else model_ref, float(v), asdict(settings)) for v in speeds]
    results = list(map(vehicle_speed_case, work)) if mapper is None else list(mapper(vehicle_speed_case, work))
    return _collect(speeds, results, settings, time.perf_counter() - started, workers)


def invalid_runs(result) -> list[str]:
    """'V m/s (large: off_table)', ... for every run that left the tables or is too short to classify."""
    bad = []
    for case in result.cases:
        for start in ("large", "small"):
            if case[start]["state"] in ("off_table", "stopped"):
                bad.append(f"{case['speed']:g} m/s ({start} disturbance: {case[start]['state']}"
                           + (f", {case[start]['event']}" if case[start]["event"] and
                              case[start]["state"] != "off_table" else "") + ")")
    return bad


__all__ = ["body_lengths", "mode_amplitudes", "critical_mode", "run_one", "vehicle_speed_case",
           "run_vehicle_bifurcation", "invalid_runs"]
