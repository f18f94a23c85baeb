"""The disk-wheel benchmark model (paper sec. 3, eq. 8-14, Fig. 8; spec disk-benchmark.md).

A rigid disk driven by a constant moment M against quadratic drag, on rigid flat ground,
with a Hertzian normal contact (eq. 13) and a linear friction law (eq. 14). State
y = (q1, q2, q3, dq1/dt, dq2/dt, dq3/dt); rolling forward means dq3/dt < 0 and the
surface angle in contact is tau = -q3 (eq. 11).
"""

from __future__ import annotations

import math

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, field_validator

from railwear.models import disk_kernel
from railwear.models.base import DynamicalModel, ModelError
from railwear.models.kernels import DISK


class DiskParameters(BaseModel):
    """Parameters of the disk benchmark (SI units; defaults from the paper's Fig. 8)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    contact_stiffness: float = Field(1.6742e9, gt=0, description="k, Hertz stiffness [N/m^1.5]")
    contact_damping: float = Field(100.0, ge=0, description="d, contact damping [N s/m]")
    friction_slope: float = Field(0.2, gt=0, description="mu, linear friction law slope [s/m]")
    mass: float = Field(300.0, gt=0, description="m, wheel mass [kg]")
    inertia: float = Field(37.5, gt=0, description="J, polar moment of inertia [kg m^2]")
    drag: float = Field(0.5, gt=0, description="c, quadratic drag coefficient [N s^2/m^2]")
    load: float = Field(-50000.0, description="F_G, external vertical load (negative: down) [N]")
    gravity: float = Field(-9.81, description="g, gravitational acceleration (negative: down) [m/s^2]")
    moment: float = Field(-225.0, description="M, driving moment (negative drives forward) [N m]")
    frozen_normal_force: bool = Field(
        False, description="friction uses the static load -(F_G + m g) instead of F_N (Fig. 11)"
    )

    @field_validator("moment")
    @classmethod
    def _drives_forward(cls, value: float) -> float:
        if not value < 0:
            raise ValueError(f"the driving moment must be negative (forward rolling), got {value} N m")
        return value

    @property
    def static_normal_force(self) -> float:
        """-(F_G + m g) [N]: the normal force of the round wheel at rest in the vertical."""
        value = -(self.load + self.mass * self.gravity)
        if value <= 0:
            raise ModelError(f"load {self.load} N and weight give no downward force ({value} N)")
        return value

    def to_array(self) -> np.ndarray:
        array = np.empty(disk_kernel.N_PARAMS)
        array[disk_kernel.P_K] = self.contact_stiffness
        array[disk_kernel.P_D] = self.contact_damping
        array[disk_kernel.P_MU] = self.friction_slope
        array[disk_kernel.P_M] = self.mass
        array[disk_kernel.P_J] = self.inertia
        array[disk_kernel.P_C] = self.drag
        array[disk_kernel.P_FG] = self.load
        array[disk_kernel.P_G] = self.gravity
        array[disk_kernel.P_MOMENT] = self.moment
        array[disk_kernel.P_FROZEN] = 1.0 if self.frozen_normal_force else 0.0
        return array


def steady_state(params: DiskParameters, nominal_radius: float) -> dict:
    """Steady rolling of a perfectly round wheel of radius R0 [m] (spec, 'Steady state').

    Returns speed v [m/s], normal force [N], penetration delta [m], centre height q2 [m],
    friction force F_R [N], slip s [m/s], rotation rate dq3/dt [rad/s], power P [W].
    """
    speed = math.sqrt(-params.moment / (nominal_radius * params.drag))
    normal_force = params.static_normal_force
    penetration = (normal_force / params.contact_stiffness) ** (2.0 / 3.0)
    friction = -params.moment / nominal_radius
    slip = -friction / (params.friction_slope * normal_force)
    return {
        "speed": speed,
        "normal_force": normal_force,
        "penetration": penetration,
        "height": nominal_radius - penetration,
        "friction_force": friction,
        "slip": slip,
        "rotation_rate": (slip - speed) / nominal_radius,
        "power": params.friction_slope * normal_force * slip**2,
    }


class DiskModel(DynamicalModel):
    """Disk wheel on flat ground; the surface is a periodic radius function r(tau)."""

    model_id = DISK
    name = "disk"
    state_names = ("q1", "q2", "q3", "dq1", "dq2", "dq3")
    state_units = ("m", "m", "rad", "m/s", "m/s", "rad/s")
    phase_portrait = (1, 4)

    def __init__(self, parameters: DiskParameters | None = None, characteristic_radius: float = 0.5):
        self.parameters = parameters or DiskParameters()
        self.characteristic_radius = characteristic_radius

    def parameter_array(self) -> np.ndarray:
        return self.parameters.to_array()

    def initial_state(self, surface) -> np.ndarray:
        """Round-wheel steady state at the surface's mean radius, tau = 0 in contact."""
        nominal = float(np.mean(surface.values))
        state = steady_state(self.parameters, nominal)
        return np.array([0.0, state["height"], 0.0, state["speed"], 0.0, state["rotation_rate"]])

    @property
    def absolute_tolerance_scale(self) -> np.ndarray:
        """Characteristic magnitudes of the state components (atol_i = atol * scale_i).

        q2's error matters relative to the wheel size; dq2's error matters through the
        q2 it integrates to, so its scale is the vertical eigenfrequency times R0 (a
        tighter dq2 tolerance costs steps without improving anything). q1 never enters
        the forces.
        """
        p = self.parameters
        radius = self.characteristic_radius
        omega = self.vertical_eigenfrequency
        speed = math.sqrt(-p.moment / (radius * p.drag))
        return np.array([1e6, radius, 2.0 * math.pi, speed, omega * radius, speed / radius])

    @property
    def vertical_eigenfrequency(self) -> float:
        """Angular frequency [rad/s] of the linearised vertical contact mode."""
        p = self.parameters
        penetration = (p.static_normal_force / p.contact_stiffness) ** (2.0 / 3.0)
        return math.sqrt(1.5 * p.contact_stiffness * math.sqrt(penetration) / p.mass)

    @property
    def max_step_hint(self) -> float:
        # An eighth of the vertical period (12 ms for the benchmark).
        return 2.0 * math.pi / self.vertical_eigenfrequency / 8.0

    def rebase_state(self, y: np.ndarray) -> np.ndarray:
        # q1 is cyclic (forces do not depend on it); q3 only through tau = -q3 mod 2 pi.
        rebased = np.array(y, dtype=np.float64)
        rebased[0] = 0.0
        rebased[2] = -((-rebased[2]) % (2.0 * math.pi))
        return rebased

    def follow_surface(self, y: np.ndarray, old_level: float, new_level: float) -> np.ndarray:
        # The centre sinks with the mean radius (the static penetration is kept) and the
        # spin rate scales so the rolling speed omega * r is kept.
        moved = np.array(y, dtype=np.float64)
        moved[1] += new_level - old_level
        moved[5] *= old_level / new_level
        return moved

    def forward_speed(self, y: np.ndarray) -> float:
        return float(y[3])

    def describe(self) -> dict:
        return {"model": self.name, **self.parameters.model_dump()}
