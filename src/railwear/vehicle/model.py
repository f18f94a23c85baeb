"""The vehicle model: wheelsets in bogie frames under a car body, on the wheelset's contact.

Equations, frames and sign conventions: :mod:`railwear.models.vehicle_kernel` and ``docs/vehicle.md``.
The contact of every wheelset is the wheelset model's (:func:`wheelset_contact`, its tables,
creep laws and normal contact); this module builds the parameter array (the wheelset's
contact block plus the vehicle block, every entry named in
:data:`railwear.models.vehicle_kernel.VEHICLE_PARAMETERS`), the state and record layouts, and the
Python API shared with the wheelset model::

    config = load_vehicle_config("configs/vehicle_s1002_uic60.toml")
    model = VehicleModel(config, speed=40.0)
    model.rhs(0.0, model.centred_state())
    ds = model.simulate(2.0, output_step=0.01)      # xarray on (time, wheelset)
    model.with_speed(50.0), model.with_track(track), model.with_events(False)
"""

from __future__ import annotations

import math

import numpy as np

from railwear.models import wheelset_kernel as WK
from railwear.models.base import HEADER_RECORD_NAMES, HEADER_RECORD_UNITS, ContactRecords, DynamicalModel, ModelError
from railwear.models.kernels import VEHICLE
from railwear.table_layout import CONTACT_NAMES
from railwear.models import vehicle_kernel as VK
from railwear.vehicle.config import VehicleRunConfig, build_vehicle_config, load_vehicle_config

__all__ = ["VehicleModel", "VehicleRunConfig", "build_vehicle_config", "load_vehicle_config"]


def state_names(config: VehicleRunConfig) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """(names, units) of the state: displacements, their rates, the spin-rate perturbations."""
    names, units = [], []
    for i in range(config.n_wheelsets):
        names += [f"wheelset{i + 1}_y", f"wheelset{i + 1}_psi"]
        units += ["m", "rad"]
    for j in range(config.vehicle.bogies):
        names += [f"bogie{j + 1}_y", f"bogie{j + 1}_psi"] + ([f"bogie{j + 1}_roll"] if config.bogie.roll else [])
        units += ["m", "rad"] + (["rad"] if config.bogie.roll else [])
    if config.vehicle.bogies == 2:
        names += ["body_y", "body_psi"] + (["body_roll"] if config.car_body.roll else [])
        units += ["m", "rad"] + (["rad"] if config.car_body.roll else [])
    if config.track_flexibility.lateral:
        names += [f"track{i + 1}_y" for i in range(config.n_wheelsets)]
        units += ["m"] * config.n_wheelsets
    rates = [name.replace("_y", "_dy").replace("_psi", "_dpsi").replace("_roll", "_droll") for name in names]
    rate_units = [unit + "/s" for unit in units]
    spins = [f"wheelset{i + 1}_omega" for i in range(config.n_wheelsets)] if config.wheelset.spin_dof else []
    return tuple(names + rates + spins), tuple(units + rate_units + ["rad/s"] * len(spins))


def record_layout(n_bogies: int) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """(names, units) of the aux records: header, per wheelset its contacts, wheels and extras,
    per bogie its secondary suspension."""
    names, units = list(HEADER_RECORD_NAMES), list(HEADER_RECORD_UNITS)
    for i in range(2 * n_bogies):
        prefix = f"wheelset{i + 1}_"
        for contact in CONTACT_NAMES:
            names += [f"{prefix}{contact}_{field}" for field in WK.CONTACT_RECORD_NAMES]
            units += list(WK.CONTACT_RECORD_UNITS)
        for wheel in ("left", "right"):
            names += [f"{prefix}{wheel}_{field}" for field in WK.WHEEL_RECORD_NAMES]
            units += list(WK.WHEEL_RECORD_UNITS)
        names += [prefix + field for field in VK.WHEELSET_EXTRA_NAMES]
        units += list(VK.WHEELSET_EXTRA_UNITS)
    for j in range(n_bogies):
        names += [f"bogie{j + 1}_{field}" for field in VK.BOGIE_RECORD_NAMES]
        units += list(VK.BOGIE_RECORD_UNITS)
    assert len(names) == VK.n_aux(n_bogies)
    return tuple(names), tuple(units)


class VehicleModel(DynamicalModel):
    """Wheelsets, bogie frames and (bogies = 2) a car body; see the module docstring."""

    model_id = VEHICLE
    name = "vehicle"
    pi_step_control = True  # rigid contact switches: PI control, no growth after a rejection

    def __init__(self, config: VehicleRunConfig | None = None, *, speed: float | None = None, track=None,
                 events: bool | None = None, surface=None):
        from railwear.wheelset.model import WheelsetModel

        self.config = config or VehicleRunConfig()
        # the wheelset model of one of the vehicle's wheelsets: its tables, its contact block
        self.contact_model = WheelsetModel(self.config.wheelset_view(), speed=speed, track=track, events=events,
                                           surface=surface)
        self.speed = self.contact_model.speed
        self.track = self.contact_model.track
        self.events_enabled = self.contact_model.events_enabled
        self.surface = self.contact_model.surface
        self.irregularity = self.contact_model.irregularity
        self.events = self.contact_model.events
        self.layout = VK.state_layout(self.config.vehicle.bogies, self.config.wheelset.spin_dof,
                                      self.config.bogie.roll, self.config.car_body.roll,
                                      self.config.track_flexibility.lateral)
        self.state_names, self.state_units = state_names(self.config)
        assert len(self.state_names) == self.layout["n_state"]
        self.n_aux = VK.n_aux(self.config.vehicle.bogies)
        self.record_names, self.record_units = record_layout(self.config.vehicle.bogies)
        self.phase_portrait = (0, self.layout["n_q"])
        self._params = np.concatenate([self.contact_model.parameter_array(), self.vehicle_parameters()])
        self._max_step_hint: float | None = None

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_config(cls, config: VehicleRunConfig, speed: float | None = None, track=None,
                    events: bool | None = None) -> "VehicleModel":
        return cls(config, speed=speed, track=track, events=events)

    @classmethod
    def from_run_config(cls, config: VehicleRunConfig) -> "VehicleModel":
        return cls(config)

    def with_speed(self, speed: float) -> "VehicleModel":
        """The same vehicle (same tables) at another speed [m/s]."""
        return VehicleModel(self.config, speed=speed, track=self.track, events=self.events_enabled, surface=self.surface)

    def with_track(self, track) -> "VehicleModel":
        return VehicleModel(self.config, speed=self.speed, track=track, events=self.events_enabled, surface=self.surface)

    def with_events(self, enabled: bool) -> "VehicleModel":
        return VehicleModel(self.config, speed=self.speed, track=self.track, events=enabled, surface=self.surface)

    def vehicle_parameters(self) -> np.ndarray:
        """The vehicle block of the parameter array (:data:`VK.VEHICLE_PARAMETERS`, SI)."""
        c = self.config
        kpy, cpy = c.primary.lateral_stiffness, c.primary.lateral_damping
        kppsi, cppsi = c.primary.yaw()
        kpphi, cpphi = c.primary.roll()
        ksphi, csphi = c.secondary.roll()
        torques = c.wheelset_torques() + [0.0] * (VK.MAX_WHEELSETS - c.n_wheelsets)
        values = {
            "n_bogies": c.vehicle.bogies, "spin_dof": float(c.wheelset.spin_dof), "frame_roll": float(c.bogie.roll),
            "body_roll": float(c.car_body.roll), "wheelset_mass": c.wheelset.mass,
            "wheelset_yaw_inertia": c.wheelset.yaw_inertia, "wheelset_spin_inertia": c.wheelset.spin_inertia,
            "nominal_radius": c.wheelset.nominal_radius, "primary_lateral_stiffness": kpy,
            "primary_lateral_damping": cpy, "primary_yaw_stiffness": kppsi, "primary_yaw_damping": cppsi,
            "primary_roll_stiffness": kpphi, "primary_roll_damping": cpphi, "bogie_mass": c.bogie.mass,
            "bogie_yaw_inertia": c.bogie.yaw_inertia, "bogie_roll_inertia": c.bogie.roll_inertia,
            "bogie_height": c.bogie.height, "semi_wheelbase": c.bogie.semi_wheelbase,
            "secondary_lateral_stiffness": c.secondary.lateral_stiffness,
            "secondary_lateral_damping": c.secondary.lateral_damping, "secondary_yaw_stiffness": c.secondary.yaw(),
            "secondary_yaw_damping": c.secondary.yaw_damping, "secondary_roll_stiffness": ksphi,
            "secondary_roll_damping": csphi, "secondary_height": c.secondary.height,
            "yaw_damper_damping": c.secondary.yaw_damper_damping,
            "yaw_damper_half_spacing": c.secondary.yaw_damper_half_spacing,
            "yaw_damper_saturation": c.secondary.yaw_damper_saturation,
            "bump_stop_clearance": c.secondary.bump_stop_clearance,
            "bump_stop_stiffness": c.secondary.bump_stop_stiffness, "bump_stop_onset": c.secondary.bump_stop_onset,
            "body_mass": c.car_body.mass, "body_yaw_inertia": c.car_body.yaw_inertia,
            "body_roll_inertia": c.car_body.roll_inertia, "body_height": c.car_body.height,
            "bogie_semi_spacing": c.car_body.bogie_semi_spacing,
            "track_lateral": float(c.track_flexibility.lateral),
            "track_lateral_stiffness": c.track_flexibility.lateral_stiffness,
            "track_lateral_damping": c.track_flexibility.lateral_damping,
            "track_lateral_mass": c.track_flexibility.lateral_mass,
        }
        for i, torque in enumerate(torques):
            values[f"torque_{i + 1}"] = torque
        names = [name for name, _, _ in VK.VEHICLE_PARAMETERS]
        if set(values) != set(names):
            raise ModelError(f"vehicle parameters do not match the layout: {sorted(set(values) ^ set(names))}")
        return np.array([float(values[name]) for name in names])

    def named_parameters(self) -> dict:
        """{name: (value, unit)} of the vehicle block (for results' attrs and the docs)."""
        block = self._params[-VK.N_VEHICLE_PARAMS:]
        return {name: (float(block[k]), unit) for k, (name, unit, _) in enumerate(VK.VEHICLE_PARAMETERS)}

    # ------------------------------------------------------------------ contract
    def parameter_array(self) -> np.ndarray:
        return self._params.copy()

    @property
    def n_wheelsets(self) -> int:
        return self.layout["n_wheelsets"]

    def centred_state(self) -> np.ndarray:
        """The centred run on tangent track: every displacement zero and, with spin_dof, every
        wheelset turning at V over its centred rolling radius (not V/r0: the tables' radius at
        zero shift differs from r0 by tenths of a millimetre, and a wheelset at V/r0 would be
        driven); found wheelset by wheelset by Brent's method on its spin acceleration, within
        +-5 % of V/r0 (two Gauss-Seidel sweeps: the wheelsets' spins couple only through the
        frames). Not Newton's: on worn wheels both wheels of a wheelset can sit in saturated
        creep at the centred position, the acceleration then jumps across the root and Newton's
        steps bounce off to absurd spins (seen at 2,000 km of the vehicle example: 5e4 rad/s).
        A wheelset without a sign change in the bracket keeps V/r0."""
        from scipy.optimize import brentq

        y = np.zeros(self.n_state)
        if not self.config.wheelset.spin_dof:
            return y
        spins = list(range(2 * self.layout["n_q"], self.n_state))
        bound = 0.05 * self.speed / self.config.wheelset.nominal_radius
        for _ in range(2):
            for j in spins:
                def acceleration(w, j=j):
                    trial = y.copy()
                    trial[j] = w
                    return float(self.rhs(0.0, trial)[j])

                lo, hi = acceleration(-bound), acceleration(bound)
                if lo == 0.0 or hi == 0.0 or np.sign(lo) == np.sign(hi):
                    continue
                y[j] = brentq(acceleration, -bound, bound, xtol=1e-12 * bound, rtol=1e-14, maxiter=200)
        return y

    def initial_state(self, surface=None) -> np.ndarray:
        """The centred state with every wheelset shifted by ``[simulation] initial_lateral``."""
        y0 = self.centred_state()
        for i in range(self.n_wheelsets):
            y0[2 * i] = self.config.simulation.initial_lateral
        return y0

    def inertias(self) -> np.ndarray:
        """Mass [kg] or inertia [kg m^2] of every displacement state, then of every spin state
        (the scale that turns an acceleration residual into a force residual)."""
        c = self.config
        out = []
        for name in self.state_names[:self.layout["n_q"]]:
            body, _, kind = name.partition("_")
            if body.startswith("wheelset"):
                out.append(c.wheelset.mass if kind == "y" else c.wheelset.yaw_inertia)
            elif body.startswith("track"):
                out.append(c.track_flexibility.lateral_mass)
            elif body.startswith("bogie"):
                out.append({"y": c.bogie.mass, "psi": c.bogie.yaw_inertia, "roll": c.bogie.roll_inertia}[kind])
            else:
                out.append({"y": c.car_body.mass, "psi": c.car_body.yaw_inertia, "roll": c.car_body.roll_inertia}[kind])
        out += [c.wheelset.spin_inertia] * (self.n_state - 2 * self.layout["n_q"])
        return np.array(out, dtype=float)

    def forward_speed(self, y) -> float:
        return self.speed

    def index(self, name: str) -> int:
        """The state index of ``name`` (ModelError naming the known states)."""
        try:
            return self.state_names.index(name)
        except ValueError:
            raise ModelError(f"vehicle: no state {name!r}; states: {', '.join(self.state_names)}") from None

    @property
    def contacts(self) -> tuple[ContactRecords, ...]:
        out = []
        for i in range(self.n_wheelsets):
            for k, name in enumerate(CONTACT_NAMES):
                base = VK.N_AUX_HEADER + i * VK.N_WHEELSET_BLOCK + k * WK.N_CONTACT_RECORDS
                out.append(ContactRecords(
                    name=f"wheelset{i + 1}_{name}", power=base + WK.K_POWER, normal_force=base + WK.K_NORMAL,
                    creep_forces=(base + WK.K_FX, base + WK.K_FY, base + WK.K_MZ),
                    creepages=(base + WK.K_XI, base + WK.K_ETA, base + WK.K_SPIN),
                    positions=(base + WK.K_WHEEL, base + WK.K_RAIL),
                    semi_axes=(base + WK.K_SEMI_A, base + WK.K_SEMI_B)))
        return tuple(out)

    @property
    def absolute_tolerance_scale(self) -> np.ndarray:
        """1 mm or mrad for displacements, that over a 20-m wavelength's period for rates, 1e-3 V/r0
        for the spin-rate perturbations (as the wheelset model)."""
        n_q, v = self.layout["n_q"], self.speed
        spins = self.n_state - 2 * n_q
        return np.concatenate([np.full(n_q, 1e-3), np.full(n_q, 1e-3 * 2 * math.pi * v / 20.0),
                               np.full(spins, 1e-3 * v / self.config.wheelset.nominal_radius)])

    @property
    def max_step_hint(self) -> float:
        """The wheelset's bound (creep damping, primary frequency) and 1/10 of the shortest
        suspension period of the frames and body [s]."""
        if self._max_step_hint is None:
            c = self.config
            rates = [2.5 / self.contact_model.max_step_hint]
            k_frame = 2 * c.primary.lateral_stiffness + c.secondary.lateral_stiffness
            rates.append(math.sqrt(k_frame / c.bogie.mass))
            kppsi, _ = c.primary.yaw()
            k_yaw = 2 * kppsi + 2 * c.primary.lateral_stiffness * c.bogie.semi_wheelbase**2 + c.secondary.yaw()
            rates.append(math.sqrt(k_yaw / c.bogie.yaw_inertia))
            if c.bogie.roll:
                kpphi, _ = c.primary.roll()
                ksphi, _ = c.secondary.roll()
                rates.append(math.sqrt((2 * kpphi + ksphi) / c.bogie.roll_inertia))
            self._max_step_hint = 2.5 / max(rates)
        return self._max_step_hint

    # ------------------------------------------------------------------ evaluation
    def rhs(self, t: float, y) -> np.ndarray:
        """dy/dt [state units per s] by the numba kernel."""
        state = np.ascontiguousarray(y, dtype=np.float64)
        if state.shape != (self.n_state,):
            raise ModelError(f"state must have {self.n_state} entries ({', '.join(self.state_names)}), "
                             f"got shape {state.shape}")
        dydt = np.zeros(self.n_state)
        VK.vehicle_rhs(float(t), state, self._params, self.surface.kind, self.surface.coefficients, dydt,
                       np.zeros(self.n_aux))
        return dydt

    def aux(self, t: float, y, surface=None) -> np.ndarray:
        surface = surface or self.surface
        state = np.ascontiguousarray(y, dtype=np.float64)
        aux = self.new_aux()
        VK.vehicle_rhs(float(t), state, self._params, surface.kind, surface.coefficients, np.zeros(self.n_state), aux)
        return aux

    def records(self, t: float, y, surface=None) -> dict:
        """Named records at (t, y) (see ``record_names`` and ``record_units``)."""
        return dict(zip(self.record_names, (float(v) for v in self.aux(t, y, surface))))

    def wheelset_records(self, t: float, y, wheelset: int) -> dict:
        """The records of wheelset ``wheelset`` (1 = leading) under the wheelset model's names
        (``left_1_normal_force``, ``left_lateral_force``, ...)."""
        prefix = f"wheelset{wheelset}_"
        return {name[len(prefix):]: value for name, value in self.records(t, y).items() if name.startswith(prefix)}

    def record_unit(self, name: str) -> str:
        return self.record_units[self.record_names.index(name)]

    # ------------------------------------------------------------------ reference
    def rhs_reference(self, t: float, y, surface=None):
        """(dydt, aux) in plain numpy, written independently of the kernel (conformance)."""
        from railwear.vehicle.reference import reference_rhs

        surface = surface or self.surface
        return reference_rhs(self, t, np.asarray(y, dtype=float), surface.coefficients)

    @classmethod
    def conformance_cases(cls):
        from railwear.vehicle.reference import conformance_cases

        return conformance_cases(cls)

    # ------------------------------------------------------------------ simulation
    def simulate(self, duration: float, y0=None, output_step: float | None = None, track=None,
                 events: bool | None = None, settings=None):
        """Integrate for ``duration`` [s] from ``y0`` (default: initial_state), samples every
        ``output_step`` [s]; an xarray Dataset on (time, wheelset) (:mod:`railwear.vehicle.simulate`)."""
        from railwear.vehicle.simulate import simulate

        model = self
        if track is not None:
            model = model.with_track(track)
        if events is not None and bool(events) != self.events_enabled:
            model = model.with_events(events)
        return simulate(model, duration, y0, output_step, settings)
