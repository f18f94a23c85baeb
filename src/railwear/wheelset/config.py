"""Run configuration of the wheelset model (``[model] name = "wheelset"``), SI units.

Sections: ``[model]``, ``[wheelset]`` (masses, suspension, load), ``[profiles]`` (conical,
standard S1002/UIC60 or profile files), ``[normal]`` (quasi-static normal contact),
``[creep]`` (law and coefficients), ``[track]`` (layout, cant, irregularities),
``[events]``, ``[inner]`` (integrator), ``[simulation]`` (speed, duration, output).
Every key has a default; unknown keys and bad values raise ``ConfigError`` naming the key,
the value and what is allowed (:func:`load_wheelset_config`).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import ClassVar, Literal

from pydantic import BaseModel, Field, ValidationError, field_validator, model_validator

from railwear.integrate.inner import InnerSettings
from railwear.strict_values import STRICT_SECTION, check_transition


class _Section(BaseModel):
    model_config = STRICT_SECTION  # strict, finite values (railwear.strict_values)


class WheelsetModelSection(_Section):
    """[model]: selects the wheelset model."""

    name: Literal["wheelset"] = "wheelset"


# a wheel is named by its diameter ("920 mm wheels"): a radius key given the diameter (slips as in
# railwear.io.config._UNIT_SLIPS: typed, the unit, typed value / SI value)
DIAMETER_SLIPS = [("a diameter", "m (the radius)", 2.0), ("a diameter in mm", "m (the radius)", 2000.0)]


# Radius of gyration sqrt(I/m) [m] of a wheelset about the vertical axis (yaw: the wheels and
# brake discs sit 0.5-1 m from the centre; 0.75-0.79 m for the shipped configs) and about the
# axle (spin: within the wheel radius; 0.25-0.37 m for the shipped configs).
GYRATION_RANGES = {"yaw_inertia": (0.2, 1.5), "spin_inertia": (0.1, 0.75)}


class WheelsetSection(_Section):
    """[wheelset]: rigid wheelset and primary suspension (defaults: a passenger-coach
    wheelset in a bogie, see configs/wheelset_s1002_uic60.toml for the sources)."""

    mass: float = Field(1568.0, ge=100.0, le=1.0e4, description="m, wheelset mass (100..10,000 kg) [kg]")
    yaw_inertia: float = Field(656.0, gt=0, description="I_z, yaw moment of inertia [kg m^2]")
    spin_inertia: float = Field(168.0, gt=0, description="I_y, moment of inertia about the axle [kg m^2]")
    contact_half_distance: float = Field(0.75, gt=0.3, lt=1.2, description="b, half distance between the contact points [m]")
    nominal_radius: float = Field(0.46, gt=0.2, le=0.75, json_schema_extra={"unit_slips": DIAMETER_SLIPS},
                                  description="r0, nominal rolling radius: half the wheel diameter (0.2..0.75 m) [m]")
    lateral_stiffness: float = Field(2.0e6, ge=0, description="k_y, primary lateral stiffness, both axle boxes [N/m]")
    lateral_damping: float = Field(0.0, ge=0, description="c_y, primary lateral damping, both axle boxes [N s/m]")
    longitudinal_stiffness: float = Field(1.0e7, ge=0, description="k_x, primary longitudinal stiffness per axle box [N/m]")
    longitudinal_damping: float = Field(0.0, ge=0, description="c_x, primary longitudinal damping per axle box [N s/m]")
    suspension_half_spacing: float = Field(1.0, gt=0, le=2.5, description="d, half lateral spacing of the axle-box springs (up to 2.5 m) [m]")
    yaw_stiffness: float | None = Field(None, ge=0, description="k_psi [N m/rad]; default 2 k_x d^2")
    yaw_damping: float | None = Field(None, ge=0, description="c_psi [N m s/rad]; default 2 c_x d^2")
    axle_load: float = Field(1.4e5, ge=1.0e4, le=6.0e5,
                             description="W, vertical load of the wheelset on the rails incl. its weight (1e4..6e5 N: 1-60 t) [N]")
    bogie_semi_wheelbase: float = Field(0.0, ge=0, le=5.0,
                                        description="a, wheelset ahead of the bogie centre [m]; the frame yaws by -a/R in curves (0: radial frame)")
    spin_dof: bool = Field(False, description="add the spin-rate perturbation about the axle as a degree of freedom")

    @property
    def yaw_stiffness_value(self) -> float:
        if self.yaw_stiffness is not None:
            return self.yaw_stiffness
        return 2.0 * self.longitudinal_stiffness * self.suspension_half_spacing**2

    @property
    def yaw_damping_value(self) -> float:
        if self.yaw_damping is not None:
            return self.yaw_damping
        return 2.0 * self.longitudinal_damping * self.suspension_half_spacing**2

    @model_validator(mode="after")
    def _load_carries_the_wheelset(self):
        if self.axle_load < self.mass * 9.81:
            raise ValueError(f"axle_load ({self.axle_load} N) must be at least the wheelset's weight m g = {self.mass * 9.81:.6g} N")
        return self

    @model_validator(mode="after")
    def _plausible_inertias(self):
        """A moment of inertia typed in t m^2 (0.7 for 700 kg m^2) would make the wheelset yaw
        or spin 1000 times too easily and still run: each must give a wheelset's radius of
        gyration sqrt(I/m) (:data:`GYRATION_RANGES`)."""
        for key, (lo, hi) in GYRATION_RANGES.items():
            value = getattr(self, key)
            radius = math.sqrt(value / self.mass)
            if lo <= radius <= hi:
                continue
            text = (f"{key} = {value:g} kg m^2 gives a radius of gyration sqrt(I/m) = {radius:.3g} m with mass = "
                    f"{self.mass:g} kg; a wheelset's lies within {lo:g}..{hi:g} m")
            if lo <= math.sqrt(1e3 * value / self.mass) <= hi:
                text += f" (it looks like t m^2: the unit is kg m^2, e.g. {1e3 * value:g})"
            raise ValueError(text)
        return self


class ProfilesSection(_Section):
    """[profiles]: the wheel/rail profile pair and its contact tables."""

    kind: Literal["conical", "standard", "files"] = "standard"
    conicity: float = Field(0.2, gt=0, le=1.0, description="lambda of conical wheels [-]")
    rail_crown_radius: float = Field(0.3, gt=0, description="conical: rail head radius for the Hertz ellipse [m]")
    wheel: Literal["S1002"] = "S1002"
    rail: Literal["UIC60"] = "UIC60"
    wheel_file: str | None = Field(None, description="files: wheel profile (SIMPACK .prw, MiniProf .whl/.ban, CSV), path relative to the config")
    rail_file: str | None = Field(None, description="files: rail profile (.prr, .ban, CSV), path relative to the config")
    wheel_file_right: str | None = Field(None, description="files: the right wheel's own profile file (default: "
                                         "wheel_file on both sides), in its own frame as every side")
    rail_file_right: str | None = Field(None, description="files: the right rail's own profile file (default: "
                                        "rail_file on both sides)")
    csv_unit: Literal["mm", "m", "um", "in"] = Field("mm", description="files: length unit of CSV (column) profile files")
    csv_mirror: bool = Field(False, description="files: CSV profiles have their flange / gauge face at +y (mirror them)")
    csv_z_up: bool = Field(False, description="files: CSV profiles have z upward (railwear's is downward)")
    wheel_flange_back_y: float | None = Field(
        None, ge=-0.3, le=0.3,
        description="files: flange back position in the wheel file's lateral coordinate (default EN 13715's -0.070, "
                    "taping line at y = 0); the wheel is moved so that its taping line is at y = 0 [m]")
    inclination: float = Field(0.025, ge=0, le=0.1, json_schema_extra={"ratio": True},
                               description="rail inclination as a ratio (1:40 = 0.025)")
    gauge: float = Field(1.435, gt=1.0, lt=1.8, description="track gauge [m]")
    flange_back: float = Field(1.360, gt=1.0, lt=1.8, description="flange back spacing [m]")
    shift_limit: float = Field(0.012, gt=0, le=0.03, description="contact tables over -limit..limit [m]")
    shift_step: float = Field(1e-4, gt=1e-6, le=1e-3, description="contact table step [m]")

    def read_side_files(self, resolve) -> dict:
        """The four profiles of ``kind = "files"``: ``wheel_left``, ``rail_left`` from
        ``wheel_file``/``rail_file`` and the right ones from ``wheel_file_right``/``rail_file_right``
        (the same objects when not given), each read and checked as :meth:`read_files` does."""
        wheel, rail = self.read_files(resolve)
        out = {"wheel_left": wheel, "rail_left": rail, "wheel_right": wheel, "rail_right": rail}
        if self.wheel_file_right is not None:
            out["wheel_right"] = self._wheel(resolve(self.wheel_file_right), "wheel_file_right")
        if self.rail_file_right is not None:
            out["rail_right"] = self._rail(resolve(self.rail_file_right), "rail_file_right")
        return out

    def _wheel(self, path, key: str = "wheel_file", flange_back_y=None):
        from railwear.io.profile_formats import read_profile
        from railwear.profiles.checks import placed_wheel
        from railwear.profiles.profile import ProfileError

        where = "[profiles] wheel_flange_back_y"
        wheel = read_profile(path, kind="wheel", columns=self.column_options())
        try:
            return placed_wheel(wheel, self.wheel_flange_back_y if flange_back_y is None else flange_back_y,
                                where=str(path), key=where)
        except ProfileError as exc:
            raise ProfileError(f"{exc} ({where} is in m" + ("" if key == "wheel_file" else f"; [profiles] {key}")
                               + ")") from None

    def _rail(self, path, key: str = "rail_file"):
        from railwear.io.profile_formats import read_profile
        from railwear.profiles.checks import canted_evidence
        from railwear.profiles.profile import ProfileError

        rail = read_profile(path, kind="rail", columns=self.column_options())
        evidence = canted_evidence(rail)
        if evidence and self.inclination > 0:
            raise ProfileError(f"[profiles] {key} {path}: {evidence}, so it is already inclined, and "
                               f"[profiles] inclination = {self.inclination:g} would tilt it a second time; "
                               f"set inclination = 0 for this rail (or give it upright)")
        return rail

    def read_files(self, resolve) -> tuple:
        """(wheel, rail) :class:`~railwear.profiles.Profile` of ``wheel_file`` and ``rail_file``
        (``resolve``: the config's, making a path absolute), read with the CSV settings; the wheel
        checked and moved into EN 13715's frame by :func:`railwear.profiles.checks.placed_wheel`
        with ``wheel_flange_back_y``. A rail whose header says it is already inclined
        (:func:`railwear.profiles.checks.canted_evidence`) with ``inclination`` > 0 is refused
        (ProfileError): it would be inclined twice."""
        return self._wheel(resolve(self.wheel_file)), self._rail(resolve(self.rail_file))

    def profile_names(self, resolve) -> dict:
        """How messages name the four profiles (:func:`railwear.geometry.wheelset.check_contacts_inside`):
        the files (``resolve``: the config's) or the standard names."""
        if self.kind == "files":
            names = {}
            for body in ("wheel", "rail"):
                left = getattr(self, f"{body}_file")
                right = getattr(self, f"{body}_file_right")
                names[f"{body}_left"] = f"[profiles] {body}_file {resolve(left)}"
                names[f"{body}_right"] = (f"[profiles] {body}_file_right {resolve(right)}" if right is not None
                                          else f"[profiles] {body}_file {resolve(left)}")
            return names
        sources = {"wheel": f"wheel {self.wheel}", "rail": f"rail {self.rail}"}
        return {f"{body}_{side}": f"[profiles] {sources[body]}" for body in sources for side in ("left", "right")}

    def column_options(self) -> dict:
        """The CSV settings as :func:`railwear.io.profile_formats.read_profile` ``columns``."""
        return {"unit": self.csv_unit, "mirror_y": self.csv_mirror, "z_down": not self.csv_z_up}

    @model_validator(mode="after")
    def _files_given(self):
        if self.kind == "files" and (self.wheel_file is None or self.rail_file is None):
            raise ValueError("kind = 'files' needs both wheel_file and rail_file")
        if self.kind != "files" and (self.wheel_file_right is not None or self.rail_file_right is not None):
            raise ValueError("wheel_file_right / rail_file_right are for kind = 'files' (with wheel_file and rail_file)")
        if self.flange_back >= self.gauge:
            raise ValueError(f"flange_back ({self.flange_back} m) must be smaller than gauge ({self.gauge} m)")
        return self


class NormalSection(_Section):
    """[normal]: quasi-static normal contact (see models/wheelset_kernel.py)."""

    contact: Literal["rigid", "elastic"] = Field(
        "rigid", description="rigid: loads from the rigid constraint shared by two_point_gap; elastic: Hertz "
                             "penetration of every contact candidate (contact/elastic_normal.py)")
    two_point_gap: float = Field(1e-4, gt=0, le=0.01,
                                 description="g_ref: a second contact point within this vertical gap shares the wheel load [m]")
    creep_iterations: int = Field(1, ge=0, le=5, description="passes including the creep forces in the vertical/roll balance")
    youngs_modulus: float = Field(2.1e11, ge=1.0e10, le=1.0e12, description="E of wheel and rail (1e10..1e12 Pa; steel 2.1e11) [Pa]")
    poisson: float = Field(0.28, ge=0, le=0.5, description="Poisson's ratio [-]")


class CreepSection(_Section):
    """[creep]: creep-force law (railwear.contact) and options."""

    law: Literal["kalker-linear", "polach", "polach-falling", "fastsim", "vermeulen-johnson", "shen-hedrick-elkins"] = "polach"
    f11: float | None = Field(None, gt=0, description="kalker-linear: fixed longitudinal creep coefficient [N] (default: Kalker from Hertz)")
    f22: float | None = Field(None, gt=0, description="kalker-linear: fixed lateral creep coefficient [N]")
    friction: float = Field(0.4, ge=0, le=1.0, description="mu, friction coefficient [-]")
    flange_friction: float | None = Field(None, ge=0, le=1.0, description="mu of contacts steeper than flange_angle, e.g. 0.15 lubricated [-] (default: friction)")
    flange_angle: float = Field(0.35, gt=0, lt=1.5, description="contact angle above which flange_friction holds [rad] (0.35 rad = 20 deg: above the S1002 tread's 0.15 rad, below its flange root's 0.26-0.6 rad)")
    flange_angle_band: float = Field(0.1, gt=0, le=0.5, description="width of the C1 blend between friction and flange_friction, centred on flange_angle [rad]")
    spin: bool = Field(True, description="include the spin creepage")
    gravitational_stiffness: bool = Field(True, description="contact angles in the normal forces and creepages (false: the contact plane is the track plane)")
    k_a: float | None = Field(None, gt=0, description="Polach's reduction in the adhesion area (default 1.0; polach-falling 1.0)")
    k_s: float | None = Field(None, gt=0, description="Polach's reduction in the slip area (default 1.0; polach-falling 0.4)")
    friction_ratio: float | None = Field(None, gt=0, le=1.0, description="polach-falling: A = mu_inf/mu0 (default 0.4)")
    friction_decay: float | None = Field(None, ge=0, description="polach-falling: B [s/m] (default 0.6)")
    fastsim_nx: int = Field(20, ge=2, le=200, description="FASTSIM cells per strip")
    fastsim_ny: int = Field(20, ge=2, le=200, description="FASTSIM strips")
    fastsim_bound: Literal["elliptical", "parabolic"] = "elliptical"

    @model_validator(mode="after")
    def _fixed_coefficients(self):
        if (self.f11 is None) != (self.f22 is None):
            raise ValueError("give both f11 and f22 or neither")
        if self.f11 is not None and self.law != "kalker-linear":
            raise ValueError(f"f11/f22 are fixed coefficients of law 'kalker-linear', not of {self.law!r}")
        return self

    @property
    def flange_friction_value(self) -> float:
        return self.friction if self.flange_friction is None else self.flange_friction

    def polach_options(self) -> tuple[float, float, float, float]:
        falling = self.law == "polach-falling"
        k_a = self.k_a if self.k_a is not None else 1.0
        k_s = self.k_s if self.k_s is not None else (0.4 if falling else 1.0)
        ratio = self.friction_ratio if self.friction_ratio is not None else (0.4 if falling else 1.0)
        decay = self.friction_decay if self.friction_decay is not None else (0.6 if falling else 0.0)
        return k_a, k_s, ratio, decay


class TrackSection(_Section):
    """[track]: design layout (tangent or curve), cant and irregularities."""

    kind: Literal["tangent", "curve"] = "tangent"
    radius: float = Field(1000.0, gt=50.0, json_schema_extra={"unit_slips": [("km", "m", 1e-3)]},
                          description="curve radius [m]")
    direction: Literal["right", "left"] = "right"
    cant: float = Field(0.0, ge=0, le=0.2, description="cant (superelevation of the outer rail) [m]")
    cant_base: float = Field(1.5, gt=0, description="lateral distance of the rail centres for the cant angle [m]")
    lead_in: float = Field(0.0, ge=0, description="tangent before the first transition [m]")
    transition_in: float = Field(0.0, ge=0, description="entry transition length [m] (curvature and cant ramp linearly)")
    arc_length: float = Field(1.0e9, gt=0, description="length of the circular arc [m]")
    transition_out: float = Field(0.0, ge=0, description="exit transition length [m]")
    irregularity: Literal["none", "ore-low", "ore-high", "file"] = "none"
    irregularity_seed: int = Field(0, ge=0, description="seed of the random irregularity")
    irregularity_scale: float = Field(1.0, ge=0, description="factor on the irregularity amplitudes")
    wavelength_min: float = Field(3.0, gt=0, description="shortest irregularity wavelength [m]")
    wavelength_max: float = Field(70.0, gt=0, description="longest irregularity wavelength [m]")
    irregularity_length: float = Field(4096.0, gt=0, description="the random irregularity repeats after this distance [m]")
    irregularity_step: float = Field(0.25, gt=0, le=2.0, description="sampling of the irregularity along the track [m]")
    irregularity_file: str | None = Field(None, description="CSV: distance, lateral, vertical, cross_level (see railwear.track.irregularity)")

    _transitions = field_validator("transition_in", "transition_out")(check_transition)

    @property
    def signed_curvature(self) -> float:
        if self.kind == "tangent":
            return 0.0
        return (1.0 if self.direction == "right" else -1.0) / self.radius

    @property
    def signed_cant_angle(self) -> float:
        if self.kind == "tangent":
            return 0.0
        return (1.0 if self.direction == "right" else -1.0) * math.asin(min(self.cant / self.cant_base, 1.0))

    def cant_deficiency(self, speed: float, gravity: float = 9.81) -> float:
        """Cant deficiency [m]: V^2 s/(g R) - cant, with s = cant_base."""
        from railwear.track.curves import cant_deficiency

        if self.kind == "tangent":
            return 0.0
        return cant_deficiency(speed, self.radius, self.cant, self.cant_base, gravity)

    @model_validator(mode="after")
    def _band(self):
        if self.wavelength_max <= self.wavelength_min:
            raise ValueError(f"wavelength_max ({self.wavelength_max} m) must exceed wavelength_min ({self.wavelength_min} m)")
        if self.irregularity == "file" and self.irregularity_file is None:
            raise ValueError("irregularity = 'file' needs irregularity_file")
        if self.irregularity_length < self.wavelength_max:
            raise ValueError(f"irregularity_length ({self.irregularity_length} m) must be >= wavelength_max")
        return self


class EventsSection(_Section):
    """[events]: conditions that stop a simulation (codes in WheelsetModel.events)."""

    enabled: bool = True
    unloading_limit: float = Field(0.9, gt=0, le=1.0, description="wheel unloading dQ/Q0 above this stops [-]")
    nadal: bool = Field(True, description="stop when Y/Q exceeds Nadal's limit on a wheel in flange contact")
    nadal_min_angle: float = Field(1.0472, gt=0, lt=1.5708, description="contact angle from which a contact counts as flange contact [rad]")
    yq_limit: float = Field(1.2, gt=0, description="stop when Y/Q of a wheel exceeds this [-]")


class WheelsetInnerSection(InnerSettings):
    """[inner]: railwear's inner-integrator settings (:class:`railwear.integrate.inner.InnerSettings`)
    with the wheelset's and the vehicle's default tolerances.

    The error norm is a physical one: ``atol`` is a fraction of each state's scale (the model's
    ``absolute_tolerance_scale``: 1 mm, 1 mrad, their rates at a 20-m wavelength, 1e-3 V/r0 for
    a spin-rate perturbation, i.e. the states that change a creepage by about 1e-3), so the
    default 1e-4 asks for 0.1 um, 0.1 urad and a creepage of about 1e-7 per step; ``rtol``
    1e-6 only acts on a state above 100 scales. Measured against DOP853 at rtol 1e-12
    (docs/wheelset.md, "Speed"): the limit cycle's amplitude to 1e-5 and its frictional
    power to 5e-4 in flange-contact hunting (before: rtol 1e-7 with atol 1e-9, which made
    the tolerance 1e-7 of the state itself and 1e-12 m near zero)."""

    rtol: float = Field(1e-6, gt=0, lt=1, allow_inf_nan=False, description="relative tolerance")
    atol: float = Field(1e-4, gt=0, allow_inf_nan=False,
                        description="absolute tolerance as a fraction of each state's physical scale "
                                    "(the model's absolute_tolerance_scale)")


class SimulationSection(_Section):
    """[simulation]: defaults of `railwear wheelset simulate`."""

    speed: float = Field(30.0, gt=0, le=200.0, description="V, forward speed [m/s]")
    duration: float = Field(5.0, gt=0, description="simulated time [s]")
    initial_lateral: float = Field(1e-3, description="initial lateral displacement [m]")
    output_step: float = Field(0.002, gt=0, description="time between output samples [s]")


class ConfigFile(_Section):
    """Base of the wheelset's whole-run configs (this one and the profile-wear run's): the
    directory of the file it was read from, paths relative to it, and its TOML text."""

    base_directory: str = Field("", exclude=True, description="directory of the config file (for relative paths)")

    def resolve(self, relative: str | None) -> Path | None:
        """A path of the config, relative to its file's directory."""
        if relative is None:
            return None
        path = Path(relative)
        return path if path.is_absolute() else Path(self.base_directory or ".") / path

    def to_toml(self) -> str:
        """The config as TOML text (for the results' attrs and the resume)."""
        from railwear.io.config import toml_text

        return toml_text(self.model_dump())

    # the model a config file of this class runs, and what a config naming another is told
    MODEL_NAME: ClassVar[str] = "wheelset"
    MODEL_HINT: ClassVar[str] = "this is a wheelset config"

    @classmethod
    def build(cls, data: dict, source: str = "config", base_directory: str | Path = ""):
        """Validate a nested dict; raise ConfigError naming the source, key, value and what is allowed."""
        from railwear.io.config import ConfigError, validation_error
        from railwear.strict_values import non_finite_message

        data = dict(data)
        message = non_finite_message(source, data)
        if message:
            raise ConfigError(message)
        model = data.get("model", {})
        if isinstance(model, dict) and model.get("name", cls.MODEL_NAME) != cls.MODEL_NAME:
            raise ConfigError(f"{source}: key 'model.name' has value {model.get('name')!r}; {cls.MODEL_HINT}, "
                              f"allowed: {cls.MODEL_NAME!r}")
        try:
            config = cls.model_validate(data, strict=True)
        except ValidationError as exc:
            raise validation_error(exc, source, cls) from None
        return config.model_copy(update={"base_directory": str(base_directory)})

    @classmethod
    def load(cls, path: str | Path):
        """Read and validate a TOML config file (ConfigError naming the file, key and value)."""
        from railwear.io.config import ConfigError, read_toml

        path = Path(path)
        if not path.is_file():
            raise ConfigError(f"{path}: no such config file")
        return cls.build(read_toml(path), source=str(path), base_directory=path.parent)


class WheelsetRunConfig(ConfigFile):
    """A whole wheelset run: one section per part."""

    model: WheelsetModelSection = WheelsetModelSection()
    wheelset: WheelsetSection = WheelsetSection()
    profiles: ProfilesSection = ProfilesSection()
    normal: NormalSection = NormalSection()
    creep: CreepSection = CreepSection()
    track: TrackSection = TrackSection()
    events: EventsSection = EventsSection()
    inner: WheelsetInnerSection = WheelsetInnerSection()
    simulation: SimulationSection = SimulationSection()


def build_wheelset_config(data: dict, source: str = "config", base_directory: str | Path = "") -> WheelsetRunConfig:
    """Validate a nested dict; raise ConfigError naming the key, the value and what is allowed."""
    return WheelsetRunConfig.build(data, source, base_directory)


def load_wheelset_config(path: str | Path) -> WheelsetRunConfig:
    """Read and validate a wheelset TOML config (raises ConfigError naming key and value)."""
    return WheelsetRunConfig.load(path)
