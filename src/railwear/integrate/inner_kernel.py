"""Compiled inner integrator (fast time t): explicit Runge-Kutta with error control.

One kernel, :func:`integrate_chunk`, advances a model (through the dispatcher
:func:`railwear.models.kernels.evaluate`) over one chunk of fast time and, when asked,
collects the dissipated energy per surface angle on the way (eq. 20, 22-23). It is a numba
kernel because it is the innermost loop of the whole simulation (about 10^4 steps per
simulated second per outer step); scipy's solve_ivp is its reference in the tests.

A chunk ends when the contact angle reaches ``target_angle`` (the last step is shortened
so that the chunk ends on it, which lets collection windows cover whole revolutions), when
t reaches ``t_stop``, or on an event (status codes below).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from railwear.models.base import (
    AUX_CONTACT_ANGLE,
    AUX_CONTACT_ANGLE_RATE,
    AUX_NORMAL_FORCE,
    AUX_POWER,
    N_AUX,
)
from railwear.models.kernels import evaluate
from railwear.wear.binning import bin_step_energy, crossing_fraction

# Status codes.
REACHED_TARGET = 0
REACHED_TIME = 1
LIFT_OFF = 2
STEP_TOO_SMALL = 3
TOO_MANY_STEPS = 4
NOT_FINITE = 5

STATUS_MESSAGES = {
    REACHED_TARGET: "reached the target contact angle",
    REACHED_TIME: "reached the stop time",
    LIFT_OFF: "lift-off: the normal force dropped to zero or below",
    STEP_TOO_SMALL: "step size underflow: loosen the tolerances or check the model for a singularity",
    TOO_MANY_STEPS: "too many steps in one chunk: raise max_steps or check the model",
    NOT_FINITE: "the state became non-finite: the model diverged (check parameters and tolerances)",
}

# Diagnostics array layout.
D_MIN_NORMAL, D_MAX_NORMAL, D_ENERGY, D_ACCEPTED, D_REJECTED, D_EVALUATIONS = range(6)
N_DIAGNOSTICS = 6

SAFETY = 0.9
MIN_FACTOR = 0.2
MAX_FACTOR = 10.0
ANGLE_TOLERANCE = 1e-10  # rad: how close a chunk ends to its target contact angle
MAX_LANDING_ATTEMPTS = 6


def new_diagnostics() -> np.ndarray:
    d = np.zeros(N_DIAGNOSTICS)
    d[D_MIN_NORMAL] = np.inf
    d[D_MAX_NORMAL] = -np.inf
    return d


@njit(cache=True)
def integrate_chunk(
    model_id,
    params,
    surface_kind,
    surface_coefficients,
    tab_a,
    tab_b,
    tab_c,
    tab_e,
    error_order,
    fsal,
    adaptive,
    y,
    t,
    h,
    t_stop,
    target_angle,
    rtol,
    atol,
    max_steps,
    h_max,
    energy_bins,
    collect,
    trace,
    trace_count,
    trace_displacement,
    trace_velocity,
    diagnostics,
):
    """Advance ``y`` (in place) from ``t``; returns (t, h_next, status, trace_count).

    tab_*: Butcher tableau; h: first trial step [s] (<= 0 picks one); t_stop [s];
    target_angle [rad] (unwrapped contact angle, np.inf for none); rtol; atol (array);
    h_max [s]: largest step (keeps explicit RK inside its stability region on lightly
    damped modes, where the error estimate alone lets a spurious oscillation grow);
    energy_bins [J] accumulate when ``collect``; trace (capacity x 3) receives
    (t, y[trace_displacement], y[trace_velocity]) at accepted steps.
    """
    n = y.shape[0]
    stages = tab_b.shape[0]
    k = np.empty((stages + 1, n))
    stage_aux = np.empty((stages + 1, N_AUX))
    y_stage = np.empty(n)
    y_new = np.empty(n)
    f_new = np.empty(n)
    aux_new = np.empty(N_AUX)
    exponent = -1.0 / (error_order + 1.0)

    evaluate(model_id, t, y, params, surface_kind, surface_coefficients, k[0], stage_aux[0])
    diagnostics[D_EVALUATIONS] += 1
    if h <= 0.0:
        h = 1e-5
    if h > h_max:
        h = h_max
    steps = 0
    closing_in = False  # the current step was shortened to land on the target angle
    landing_attempts = 0
    h_natural = h  # the step the error control wants, before shortening for a target
    while True:
        if t >= t_stop:
            return t, h, REACHED_TIME, trace_count
        if steps >= max_steps:
            return t, h, TOO_MANY_STEPS, trace_count
        final_time_step = False
        if t + h >= t_stop:
            h_natural = h
            h = t_stop - t
            final_time_step = True
        # Stages.
        for i in range(1, stages):
            for j in range(n):
                acc = 0.0
                for m in range(i):
                    acc += tab_a[i, m] * k[m, j]
                y_stage[j] = y[j] + h * acc
            evaluate(model_id, t + tab_c[i] * h, y_stage, params, surface_kind, surface_coefficients, k[i], stage_aux[i])
        diagnostics[D_EVALUATIONS] += stages - 1
        if fsal:
            for j in range(n):
                y_new[j] = y_stage[j]
                f_new[j] = k[stages - 1, j]
            for j in range(N_AUX):
                aux_new[j] = stage_aux[stages - 1, j]
        else:
            for j in range(n):
                acc = 0.0
                for m in range(stages):
                    acc += tab_b[m] * k[m, j]
                y_new[j] = y[j] + h * acc
            evaluate(model_id, t + h, y_new, params, surface_kind, surface_coefficients, f_new, aux_new)
            diagnostics[D_EVALUATIONS] += 1
        # Error control.
        error_norm = 0.0
        finite = True
        if adaptive:
            acc_sq = 0.0
            for j in range(n):
                err = 0.0
                for m in range(stages):
                    err += tab_e[m] * k[m, j]
                err *= h
                scale = atol[j] + rtol * max(abs(y[j]), abs(y_new[j]))
                ratio = err / scale
                acc_sq += ratio * ratio
            error_norm = math.sqrt(acc_sq / n)
            if not math.isfinite(error_norm):
                finite = False
        for j in range(n):
            if not math.isfinite(y_new[j]):
                finite = False
        if not finite:
            if adaptive and h > 1e-14:
                h *= MIN_FACTOR
                diagnostics[D_REJECTED] += 1
                continue
            return t, h, NOT_FINITE, trace_count
        if adaptive and error_norm > 1.0:
            h *= max(MIN_FACTOR, SAFETY * error_norm**exponent)
            diagnostics[D_REJECTED] += 1
            closing_in = False
            if h < 1e-14 * max(1.0, abs(t)):
                return t, h, STEP_TOO_SMALL, trace_count
            continue
        # Land exactly on the target angle: shorten the step and redo it.
        angle0 = stage_aux[0, AUX_CONTACT_ANGLE]
        angle1 = aux_new[AUX_CONTACT_ANGLE]
        reached = False
        if angle1 >= target_angle:
            if angle1 - target_angle <= ANGLE_TOLERANCE or landing_attempts >= MAX_LANDING_ATTEMPTS:
                reached = True
            else:
                theta = crossing_fraction(
                    target_angle,
                    angle0,
                    stage_aux[0, AUX_CONTACT_ANGLE_RATE] * h,
                    angle1,
                    aux_new[AUX_CONTACT_ANGLE_RATE] * h,
                )
                if not closing_in:
                    h_natural = h
                # Each retry interpolates over a shorter step, so the landing error shrinks fast.
                h *= max(theta, 1e-6)
                closing_in = True
                landing_attempts += 1
                continue
        # Accept the step.
        energy = 0.0
        min_normal = aux_new[AUX_NORMAL_FORCE]
        max_normal = aux_new[AUX_NORMAL_FORCE]
        for m in range(stages):
            energy += tab_b[m] * stage_aux[m, AUX_POWER]
            fn = stage_aux[m, AUX_NORMAL_FORCE]
            if fn < min_normal:
                min_normal = fn
            if fn > max_normal:
                max_normal = fn
        energy *= h
        if collect:
            bin_step_energy(
                energy_bins,
                angle0,
                stage_aux[0, AUX_CONTACT_ANGLE_RATE],
                angle1,
                aux_new[AUX_CONTACT_ANGLE_RATE],
                energy,
                stage_aux[0, AUX_POWER],
                aux_new[AUX_POWER],
                h,
            )
            diagnostics[D_ENERGY] += energy
        if min_normal < diagnostics[D_MIN_NORMAL]:
            diagnostics[D_MIN_NORMAL] = min_normal
        if max_normal > diagnostics[D_MAX_NORMAL]:
            diagnostics[D_MAX_NORMAL] = max_normal
        t = t_stop if final_time_step else t + h
        for j in range(n):
            y[j] = y_new[j]
            k[0, j] = f_new[j]
        for j in range(N_AUX):
            stage_aux[0, j] = aux_new[j]
        steps += 1
        diagnostics[D_ACCEPTED] += 1
        if trace_count < trace.shape[0]:
            trace[trace_count, 0] = t
            trace[trace_count, 1] = y[trace_displacement]
            trace[trace_count, 2] = y[trace_velocity]
            trace_count += 1
        h_used = h
        if adaptive:
            factor = MAX_FACTOR if error_norm == 0.0 else SAFETY * error_norm**exponent
            h = min(h_max, h_used * min(MAX_FACTOR, max(MIN_FACTOR, factor)))
        if closing_in or final_time_step:
            # A step shortened to land on a target says nothing about the next step's size.
            h = max(h, h_natural) if adaptive else h_natural
        closing_in = False
        landing_attempts = 0
        if min_normal <= 0.0:
            return t, h, LIFT_OFF, trace_count
        if reached:
            return t, h, REACHED_TARGET, trace_count
