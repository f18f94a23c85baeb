"""Inner (fast-time) integration: configuration and the Python face of the compiled kernel."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from railwear.integrate import inner_kernel
from railwear.integrate.tableaux import get_tableau


class InnerIntegrationError(RuntimeError):
    """The inner integration failed; the message says what to change."""


@dataclass(frozen=True)
class InnerSettings:
    """Inner integrator settings.

    method: 'dopri5' (adaptive Dormand-Prince 5(4)) or 'rk4' (fixed step);
    rtol, atol: error tolerances of the adaptive method (atol [state units], scaled per
    component by the model's ``absolute_tolerance_scale``); step: fixed step [s] for rk4 and
    the first trial step for dopri5; max_steps: per chunk.
    """

    method: str = "dopri5"
    rtol: float = 1e-9
    atol: float = 1e-9
    step: float = 1e-4
    max_steps: int = 10_000_000

    def __post_init__(self):
        get_tableau(self.method)
        for name in ("rtol", "atol", "step"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"inner.{name} must be a positive number, got {value!r}")


@dataclass
class ChunkResult:
    """What one call of :func:`advance` did."""

    t: float
    next_step: float
    status: int
    trace_count: int
    diagnostics: np.ndarray = field(repr=False)

    @property
    def message(self) -> str:
        return inner_kernel.STATUS_MESSAGES[self.status]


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

    Stops at ``t_stop`` [s], when the contact angle reaches ``target_angle`` [rad], or on
    an event (lift-off, failure). Energy per node-centred bin [J] is added to
    ``energy_bins`` when given; ``trace`` (capacity x 3) records (t, displacement,
    velocity) of the model's phase portrait.
    """
    tableau = get_tableau(settings.method)
    if energy_bins is None:
        energy_bins_arg, collect = np.zeros(1), False
    else:
        energy_bins_arg, collect = energy_bins, True
    trace_arg = np.zeros((0, 3)) if trace is None else trace
    diagnostics = inner_kernel.new_diagnostics() if diagnostics is None else diagnostics
    atol = settings.atol * model.absolute_tolerance_scale
    params = model.parameter_array() if params is None else params
    t_new, h_next, status, count = inner_kernel.integrate_chunk(
        model.model_id,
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
        float(model.max_step_hint),
        energy_bins_arg,
        collect,
        trace_arg,
        int(trace_count),
        int(model.phase_portrait[0]),
        int(model.phase_portrait[1]),
        diagnostics,
    )
    return ChunkResult(t_new, h_next, status, count, diagnostics)


def solve(model, surface, y0, t_end: float, settings: InnerSettings) -> np.ndarray:
    """State at t_end [s] from y0 at t = 0 (no collection); raises on failure."""
    y = np.array(y0, dtype=np.float64)
    result = advance(model, surface, y, 0.0, settings, t_stop=t_end)
    if result.status not in (inner_kernel.REACHED_TIME, inner_kernel.LIFT_OFF):
        raise InnerIntegrationError(result.message)
    return y
