"""Inner (fast-time) integration: configuration and the Python face of the compiled kernel."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np
from pydantic import BaseModel, Field, field_validator

from railwear.integrate import inner_kernel
from railwear.integrate.tableaux import get_tableau
from railwear.strict_values import STRICT_SECTION
from railwear.outcome import Outcome


# A chunk bounded by time alone (no target angle) that needs more than this many times max_steps
# steps at the model's largest stable step (``max_step_hint``) fails at once (see :func:`advance`).
HOPELESS_STEPS = 100


class InnerIntegrationError(RuntimeError):
    """The inner integration failed; the message says what to change."""


class Settings(BaseModel):
    """Base of validated settings sections (pydantic, frozen, unknown keys rejected).

    A run config validates the same class as its section (``[inner]``, ``[collection]``);
    built by hand (``InnerSettings(rtol=-1)``) a bad value raises pydantic's
    ValidationError (a ValueError) naming the key, the value and what is allowed.
    """

    model_config = STRICT_SECTION  # strict, finite values (railwear.strict_values)
    section: ClassVar[str] = "settings"


class InnerSettings(Settings):
    """Inner integrator settings (the run config's ``[inner]`` section).

    method: 'dopri5' (adaptive Dormand-Prince 5(4)) or 'rk4' (fixed step);
    rtol, atol: error tolerances of the adaptive method (atol [state units], scaled per
    component by the model's ``absolute_tolerance_scale``); step: fixed step [s] for rk4 and
    the first trial step for dopri5; max_steps: per chunk.
    """

    section: ClassVar[str] = "inner"

    method: str = Field("dopri5", description="'dopri5' (adaptive) or 'rk4' (fixed step)")
    rtol: float = Field(1e-9, gt=0, lt=1, allow_inf_nan=False, description="relative tolerance")
    atol: float = Field(1e-9, gt=0, allow_inf_nan=False,
                        description="absolute tolerance, scaled per state component by the model")
    step: float = Field(1e-4, gt=0, le=0.1, allow_inf_nan=False, description="rk4 step / first trial step [s]")
    max_steps: int = Field(10_000_000, ge=1, description="most steps in one integration chunk")

    @field_validator("method")
    @classmethod
    def _known_method(cls, value: str) -> str:
        get_tableau(value)
        return value


@dataclass
class ChunkResult:
    """What one call of :func:`advance` did.

    status: the kernel's status code (inner_kernel.REACHED_TARGET, ...); outcome: the same
    as an :class:`railwear.outcome.Outcome` (CONVERGED when the chunk reached its target or
    stop time, EVENT with the model's event, FAILURE otherwise).
    """

    t: float
    next_step: float
    status: int
    trace_count: int
    diagnostics: np.ndarray = field(repr=False)
    outcome: Outcome = field(default_factory=Outcome.converged)

    @property
    def message(self) -> str:
        return self.outcome.message or inner_kernel.STATUS_MESSAGES[self.status]

    @property
    def event_code(self) -> int:
        return int(self.diagnostics[inner_kernel.D_EVENT_CODE]) if self.status == inner_kernel.EVENT else 0


def chunk_outcome(model, status: int, t: float, diagnostics: np.ndarray) -> Outcome:
    """The Outcome of a chunk that ended with kernel status ``status`` at fast time t [s]."""
    if status in (inner_kernel.REACHED_TARGET, inner_kernel.REACHED_TIME):
        return Outcome.converged(inner_kernel.STATUS_MESSAGES[status])
    if status == inner_kernel.EVENT:
        code = int(diagnostics[inner_kernel.D_EVENT_CODE])
        event = model.event(code)
        return Outcome.event(code, event.name, t, float(diagnostics[inner_kernel.D_EVENT_ANGLE]),
                             f"{event.name} at t = {t:.6g} s ({event.description})")
    return Outcome.failure(inner_kernel.STATUS_MESSAGES[status])


def advance(
    model,
    surface,
    y: np.ndarray,
    t: float,
    settings: InnerSettings,
    *,
    step: float | None = None,
    t_stop: float = np.inf,
    target_angle: float = np.inf,
    energy_bins: np.ndarray | None = None,
    trace: np.ndarray | None = None,
    trace_count: int = 0,
    diagnostics: np.ndarray | None = None,
    params: np.ndarray | None = None,
) -> ChunkResult:
    """Advance the model state ``y`` (in place) from fast time ``t`` [s].

    Stops at ``t_stop`` [s], when the contact angle reaches ``target_angle`` [rad], on a
    model event (``result.outcome`` says which) or on a failure. Energy per node-centred bin [J] is added to
    ``energy_bins`` when given; ``trace`` (capacity x 3) records (t, displacement,
    velocity) of the model's phase portrait. A chunk bounded by ``t_stop`` alone that would need
    more than ``HOPELESS_STEPS`` times ``max_steps`` steps even at the model's ``max_step_hint``
    fails with TOO_MANY_STEPS without integrating (the state untouched).
    """
    tableau = get_tableau(settings.method)
    diagnostics = inner_kernel.new_diagnostics() if diagnostics is None else diagnostics
    h_max = float(model.max_step_hint)
    if (tableau.adaptive and math.isfinite(t_stop) and not math.isfinite(target_angle)
            and (t_stop - t) > HOPELESS_STEPS * h_max * settings.max_steps):
        # a chunk bounded by time alone that needs more than 100 x max_steps steps even at the
        # model's largest stable step:
        # fail now with TOO_MANY_STEPS rather than after max_steps of them (a speed of 1e-9 m/s
        # gives a step bound of 2e-13 s: 50 s of CPU for a result known at the start); a chunk
        # that is merely a few times too long still runs its max_steps, so that the failure
        # says where the integration got to
        status = inner_kernel.TOO_MANY_STEPS
        return ChunkResult(float(t), float(step if step is not None else settings.step), status, int(trace_count),
                           diagnostics, chunk_outcome(model, status, float(t), diagnostics))
    if energy_bins is None:
        energy_bins_arg, collect = np.zeros(1), False
    else:
        energy_bins_arg, collect = energy_bins, True
    trace_arg = np.zeros((0, 3)) if trace is None else trace
    atol = settings.atol * model.absolute_tolerance_scale
    params = model.parameter_array() if params is None else params
    t_new, h_next, status, count = inner_kernel.integrate_chunk(
        inner_kernel.kernel_tag(model.model_id, surface.kind, tableau.code),
        int(model.n_aux),
        params,
        surface.kind,
        surface.coefficients,
        tableau.code,
        tableau.adaptive,
        y,
        float(t),
        float(step if step is not None else settings.step),
        float(t_stop),
        float(target_angle),
        float(settings.rtol),
        atol,
        int(settings.max_steps),
        h_max,
        energy_bins_arg,
        collect,
        trace_arg,
        int(trace_count),
        int(model.phase_portrait[0]),
        int(model.phase_portrait[1]),
        diagnostics,
        bool(getattr(model, "pi_step_control", False)),
    )
    return ChunkResult(t_new, h_next, status, count, diagnostics, chunk_outcome(model, status, t_new, diagnostics))


def solve(model, surface, y0, t_end: float, settings: InnerSettings) -> np.ndarray:
    """State at t_end [s] from y0 at t = 0 (no collection), or where an event stopped it;
    raises on failure."""
    y = np.array(y0, dtype=np.float64)
    result = advance(model, surface, y, 0.0, settings, t_stop=t_end)
    if result.outcome.is_failure:
        raise InnerIntegrationError(result.message)
    return y


def kernels_cached(model_id: int = 0, surface_kind: int = 0) -> bool:
    """True when numba's on-disk cache holds the compiled inner kernels (dopri5) of this
    model and surface kind for the current sources: the first integration will not compile.

    For progress messages such as "compiling kernels (first run only)"; a heuristic that
    never raises (False when in doubt). model_id: ``railwear.models.kernels.DISK`` (0), ...;
    surface_kind: ``railwear.surfaces.kernels.PERIODIC_BSPLINE`` (0), ``TREAD``, ...
    """
    try:
        from numba import typeof

        from railwear.integrate.tableaux import METHOD_DOPRI5
        from railwear.models.kernels import evaluate_point, model_tag

        checks = ((inner_kernel.integrate_chunk, typeof(inner_kernel.kernel_tag(model_id, surface_kind, METHOD_DOPRI5))),
                  (evaluate_point, typeof(model_tag(model_id, surface_kind))))
        for dispatcher, tag_type in checks:
            index = dispatcher._cache._cache_file._load_index()
            if not any(key[0] and key[0][0] == tag_type for key in index):
                return False
        return True
    except Exception:  # noqa: BLE001 - a heuristic for a progress message
        return False
