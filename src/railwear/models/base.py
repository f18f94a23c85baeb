"""The dynamical-model contract (fast time scale, paper eq. 2 and 18).

A model couples to the rest of railwear only through this contract; the integrators,
the wear collector and the driver never know which model they run.

Subclass contract (``DynamicalModel``)
--------------------------------------
- ``model_id``: the integer the compiled dispatcher :func:`railwear.models.kernels.evaluate`
  switches on. A new model adds one branch there and a kernel
  ``rhs(t, y, params, surface_kind, surface_coefficients, dydt, aux)`` that writes
  ``dydt`` (state derivative) and ``aux`` (contact outputs, layout below).
- ``state_names`` / ``state_units``: the state layout ``y``.
- ``parameter_array()``: the float64 array the kernel reads (validated parameters, SI).
- ``initial_state(surface)``: the state to start the first collection from.
- ``absolute_tolerance_scale``: per-component scale of the inner integrator's atol
  (positions that never enter the forces may be loose).
- ``rebase_state(y)``: the same physical state with cyclic coordinates shifted to small
  values (called between integration chunks so relative tolerances stay meaningful).
- ``max_step_hint``: the largest inner step [s] the model tolerates (about 1/8 of its
  shortest eigenperiod), inf for none.
- ``phase_portrait``: indices (displacement, velocity) for the phase-portrait trace.
- ``forward_speed(y)``: the vehicle's forward speed [m/s] in state y (for reports).
- ``follow_surface(y, old_level, new_level)``: the state moved quasi-statically with a
  change of the surface's mean level [m] (an outer step lowers the surface at once;
  without this the jump would kick off an artificial free vibration). Default: unchanged.

Aux layout written by every kernel (``N_AUX`` entries)
------------------------------------------------------
``AUX_POWER`` frictional power P >= 0 [W]; ``AUX_NORMAL_FORCE`` F_N [N];
``AUX_CONTACT_ANGLE`` surface angle in contact, unwrapped [rad];
``AUX_CONTACT_ANGLE_RATE`` its time derivative [rad/s] (> 0 when rolling forward);
``AUX_LATERAL_POSITION`` lateral position of the contact on the surface [m] (0 if none).
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np

AUX_POWER = 0
AUX_NORMAL_FORCE = 1
AUX_CONTACT_ANGLE = 2
AUX_CONTACT_ANGLE_RATE = 3
AUX_LATERAL_POSITION = 4
N_AUX = 5


class ModelError(ValueError):
    """A model was given a state or surface it cannot work with."""


class DynamicalModel(ABC):
    """Base class of fast-time-scale models; see the module docstring for the contract."""

    model_id: int
    name: str
    state_names: tuple[str, ...]
    state_units: tuple[str, ...]
    phase_portrait: tuple[int, int]

    @property
    def n_state(self) -> int:
        return len(self.state_names)

    @abstractmethod
    def parameter_array(self) -> np.ndarray:
        """Parameters as the float64 array the kernel reads."""

    @abstractmethod
    def initial_state(self, surface) -> np.ndarray:
        """State y0 at the start of the first collection window."""

    @property
    def absolute_tolerance_scale(self) -> np.ndarray:
        return np.ones(self.n_state)

    @property
    def max_step_hint(self) -> float:
        return float("inf")

    def rebase_state(self, y: np.ndarray) -> np.ndarray:
        return y

    def follow_surface(self, y: np.ndarray, old_level: float, new_level: float) -> np.ndarray:
        return y

    @abstractmethod
    def forward_speed(self, y: np.ndarray) -> float:
        """Forward speed [m/s] in state y."""
