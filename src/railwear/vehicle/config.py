"""Run configuration of the vehicle model (``[model] name = "vehicle"``), SI units.

Sections: ``[model]``, ``[vehicle]`` (how many bogies), ``[wheelset]``, ``[primary]``,
``[bogie]``, ``[secondary]``, ``[car_body]``, and the wheelset model's ``[profiles]``,
``[normal]``, ``[creep]``, ``[track]``, ``[events]``, ``[inner]``, ``[simulation]``
(:mod:`railwear.wheelset.config`). Every key has a default (a passenger coach, see
``configs/vehicle_s1002_uic60.toml`` for the sources); unknown keys and bad values raise
``ConfigError`` naming the key, the value and what is allowed. Values are strict: a number
typed as a string, inf or nan is refused.
"""

from __future__ import annotations

from typing import ClassVar, Literal

from pydantic import BaseModel, Field, model_validator

from railwear.strict_values import STRICT_SECTION
from railwear.wheelset.config import (
    GYRATION_RANGES,
    ConfigFile,
    CreepSection,
    EventsSection,
    NormalSection,
    ProfilesSection,
    SimulationSection,
    TrackSection,
    WheelsetInnerSection,
    WheelsetSection,
)


class _Section(BaseModel):
    model_config = STRICT_SECTION


class VehicleModelSection(_Section):
    """[model]: selects the vehicle model."""

    name: Literal["vehicle"] = "vehicle"


class VehicleSection(_Section):
    """[vehicle]: the layout."""

    # an int in 1..2, not Literal[1, 2]: the Literal took true for 1
    bogies: int = Field(
        1, ge=1, le=2, description="1: one two-axle bogie under a car body guided along the track centre line (the leading "
                       "bogie of a wear study); 2: a car body with lateral, yaw and roll on two bogies")


class VehicleWheelsetSection(_Section):
    """[wheelset]: the rigid wheelsets (all alike)."""

    mass: float = Field(1813.0, ge=100.0, le=1.0e4, description="m_w, wheelset mass (100..10,000 kg) [kg]")
    yaw_inertia: float = Field(1120.0, gt=0, description="I_z, yaw moment of inertia [kg m^2]")
    spin_inertia: float = Field(112.0, gt=0, description="I_y, moment of inertia about the axle [kg m^2]")
    contact_half_distance: float = Field(0.75, gt=0.3, lt=1.2, description="b, half distance between the contact points [m]")
    nominal_radius: float = Field(0.46, gt=0.2, le=0.75, description="r0, nominal rolling radius (0.2..0.75 m) [m]")
    spin_dof: bool = Field(True, description="each wheelset's spin is a degree of freedom (an unpowered wheelset rolls freely)")
    torque: float = Field(0.0, ge=-5.0e4, le=5.0e4, description="traction (> 0) or braking (< 0) torque on every wheelset, with spin_dof [N m]")
    torques: list[float] | None = Field(None, description="per-wheelset torques, leading first (replaces torque) [N m]")

    @model_validator(mode="after")
    def _plausible(self):
        for key, (lo, hi) in GYRATION_RANGES.items():
            radius = (getattr(self, key) / self.mass) ** 0.5
            if not lo <= radius <= hi:
                text = (f"{key} = {getattr(self, key):g} kg m^2 gives a radius of gyration sqrt(I/m) = {radius:.3g} m with "
                        f"mass = {self.mass:g} kg; a wheelset's lies within {lo:g}..{hi:g} m")
                if lo <= (1e3 * getattr(self, key) / self.mass) ** 0.5 <= hi:
                    text += f" (it looks like t m^2: the unit is kg m^2, e.g. {1e3 * getattr(self, key):g})"
                raise ValueError(text)
        if self.torques is not None and any(abs(t) > 5.0e4 for t in self.torques):
            raise ValueError(f"torques {self.torques} N m: each within -50,000..50,000 N m")
        return self


class PrimarySection(_Section):
    """[primary]: the primary suspension of one wheelset (both axle boxes together where noted)."""

    lateral_stiffness: float = Field(7.768e6, ge=0, le=1e9, description="k_py, lateral stiffness, both axle boxes [N/m]")
    lateral_damping: float = Field(0.0, ge=0, le=1e8, description="c_py, lateral damping, both axle boxes [N s/m]")
    longitudinal_stiffness: float = Field(31.391e6, ge=0, le=1e9, description="k_px per axle box [N/m]")
    longitudinal_damping: float = Field(0.0, ge=0, le=1e8, description="c_px per axle box [N s/m]")
    vertical_stiffness: float = Field(1.22e6, ge=0, le=1e9, description="k_pz per axle box [N/m]")
    vertical_damping: float = Field(4.0e3, ge=0, le=1e8, description="c_pz per axle box [N s/m]")
    half_spacing: float = Field(1.0, gt=0, le=2.5, description="d_p, lateral half spacing of the axle boxes [m]")
    yaw_stiffness: float | None = Field(None, ge=0, le=1e10, description="k_ppsi; default 2 k_px d_p^2 [N m/rad]")
    yaw_damping: float | None = Field(None, ge=0, le=1e9, description="c_ppsi; default 2 c_px d_p^2 [N m s/rad]")

    def yaw(self) -> tuple[float, float]:
        d2 = 2.0 * self.half_spacing**2
        return (self.yaw_stiffness if self.yaw_stiffness is not None else self.longitudinal_stiffness * d2,
                self.yaw_damping if self.yaw_damping is not None else self.longitudinal_damping * d2)

    def roll(self) -> tuple[float, float]:
        d2 = 2.0 * self.half_spacing**2
        return self.vertical_stiffness * d2, self.vertical_damping * d2


class BogieSection(_Section):
    """[bogie]: the bogie frames (all alike)."""

    # no upper bounds: a frame that cannot move (a huge mass) is the wheelset model's limit case
    mass: float = Field(2615.0, ge=100.0, description="frame mass (at least 100 kg) [kg]")
    yaw_inertia: float = Field(3067.0, gt=0, description="frame yaw inertia [kg m^2]")
    roll_inertia: float = Field(1722.0, gt=0, description="frame roll inertia [kg m^2]")
    height: float = Field(0.6, gt=0, le=3.0, description="centre of gravity above the rail [m]")
    semi_wheelbase: float = Field(1.28, ge=0, le=5.0, description="a: the wheelsets at +-a from the frame centre [m]")
    roll: bool = Field(True, description="the frames roll (false: their roll is locked)")


class SecondarySection(_Section):
    """[secondary]: the secondary suspension of one bogie (both sides together where noted)."""

    lateral_stiffness: float = Field(0.32e6, ge=0, description="k_sy, lateral stiffness, both sides [N/m]")
    lateral_damping: float = Field(64.0e3, ge=0, le=1e8, description="c_sy, lateral damping, both sides [N s/m]")
    longitudinal_stiffness: float = Field(0.16e6, ge=0, le=1e9, description="k_sx per side [N/m]")
    vertical_stiffness: float = Field(0.43e6, ge=0, le=1e9, description="k_sz per side [N/m]")
    vertical_damping: float = Field(20.0e3, ge=0, le=1e8, description="c_sz per side [N s/m]")
    half_spacing: float = Field(1.0, gt=0, le=2.5, description="d_s, lateral half spacing of the springs [m]")
    anti_roll_stiffness: float = Field(0.0, ge=0, le=1e9, description="anti-roll bar [N m/rad]")
    height: float = Field(0.9, gt=0, le=3.0, description="H_s, height of the secondary suspension above the rail [m]")
    yaw_stiffness: float | None = Field(None, ge=0, description="k_spsi; default 2 k_sx d_s^2 [N m/rad]")
    yaw_damping: float = Field(0.0, ge=0, le=1e9, description="c_spsi, linear yaw damping [N m s/rad]")
    yaw_damper_damping: float = Field(0.0, ge=0, le=1e8, description="yaw damper coefficient per side (0: none) [N s/m]")
    yaw_damper_half_spacing: float = Field(1.2, gt=0, le=2.5, description="lateral half spacing of the yaw dampers [m]")
    yaw_damper_saturation: float = Field(0.0, ge=0, le=1e6, description="yaw damper force limit (0: linear) [N]")
    bump_stop_clearance: float = Field(0.025, ge=0, le=0.2, description="lateral clearance of the bump stop [m]")
    bump_stop_stiffness: float = Field(0.0, ge=0, le=1e9, description="bump stop stiffness beyond the clearance (0: none) [N/m]")
    bump_stop_onset: float = Field(0.002, gt=0, le=0.05, description="width of the bump stop's quadratic onset [m]")

    def yaw(self) -> float:
        if self.yaw_stiffness is not None:
            return self.yaw_stiffness
        return 2.0 * self.longitudinal_stiffness * self.half_spacing**2

    def roll(self) -> tuple[float, float]:
        d2 = 2.0 * self.half_spacing**2
        return self.vertical_stiffness * d2 + self.anti_roll_stiffness, self.vertical_damping * d2


class CarBodySection(_Section):
    """[car_body]: the car body."""

    mass: float = Field(32000.0, ge=1000.0, le=2.0e5, description="m_c, car body mass (1,000..200,000 kg) [kg]")
    yaw_inertia: float = Field(1.97e6, gt=0, le=1e8, description="yaw inertia [kg m^2]")
    roll_inertia: float = Field(56800.0, gt=0, le=1e7, description="roll inertia [kg m^2]")
    height: float = Field(2.0, gt=0, le=5.0, description="centre of gravity above the rail [m]")
    bogie_semi_spacing: float = Field(9.5, gt=0, le=30.0, description="l: bogie centres at +-l from the body centre [m]")
    roll: bool = Field(True, description="the car body rolls (bogies = 2)")


class TrackFlexibilitySection(_Section):
    """[track_flexibility]: the track's lateral flexibility under every wheelset (both rails
    together as one mass on a spring and damper to the ground; docs/vehicle.md).

    Default stiffness and damping: the lateral track values of the Manchester benchmarks
    (S. Iwnicki, "The Manchester benchmarks for rail vehicle simulation", Vehicle System
    Dynamics 30 (1998) 295-313), 43 MN/m and 240 kN s/m, quoted from memory and not checked
    against the paper here. The mass is railwear's assumption (both rails over about 3 m with
    part of the sleepers): it sets the track's lateral resonance (sqrt(k/m)/(2 pi) = 74 Hz),
    not its quasi-static deflection (F/k: 1.2 mm under 50 kN)."""

    lateral: bool = Field(False, description="the track moves laterally under every wheelset (false: laterally rigid)")
    lateral_stiffness: float = Field(43.0e6, gt=0, le=1e10, description="k_t, under one wheelset, both rails [N/m]")
    lateral_damping: float = Field(240.0e3, ge=0, le=1e8, description="c_t, under one wheelset, both rails [N s/m]")
    lateral_mass: float = Field(200.0, ge=10.0, le=1.0e4, description="m_t, moving with one wheelset (10..10,000 kg) [kg]")


class VehicleRunConfig(ConfigFile):
    """A whole vehicle run: one section per part."""

    MODEL_NAME: ClassVar[str] = "vehicle"
    MODEL_HINT: ClassVar[str] = "this is a vehicle config"

    model: VehicleModelSection = VehicleModelSection()
    vehicle: VehicleSection = VehicleSection()
    wheelset: VehicleWheelsetSection = VehicleWheelsetSection()
    primary: PrimarySection = PrimarySection()
    bogie: BogieSection = BogieSection()
    secondary: SecondarySection = SecondarySection()
    car_body: CarBodySection = CarBodySection()
    track_flexibility: TrackFlexibilitySection = TrackFlexibilitySection()
    profiles: ProfilesSection = ProfilesSection()
    normal: NormalSection = NormalSection()
    creep: CreepSection = CreepSection()
    track: TrackSection = TrackSection()
    events: EventsSection = EventsSection()
    inner: WheelsetInnerSection = WheelsetInnerSection()
    simulation: SimulationSection = SimulationSection()

    @model_validator(mode="after")
    def _torques(self):
        n = 2 * self.vehicle.bogies
        torques = self.wheelset.torques
        if torques is not None and len(torques) != n:
            raise ValueError(f"[wheelset] torques has {len(torques)} values; the vehicle has {n} wheelsets")
        if (torques is not None or self.wheelset.torque != 0.0) and not self.wheelset.spin_dof:
            raise ValueError("[wheelset] torque needs spin_dof = true (a wheelset at forced spin takes no torque)")
        return self

    @property
    def n_wheelsets(self) -> int:
        return 2 * self.vehicle.bogies

    def wheelset_torques(self) -> list[float]:
        if self.wheelset.torques is not None:
            return list(self.wheelset.torques)
        return [self.wheelset.torque] * self.n_wheelsets

    def static_loads(self) -> dict:
        """Static loads [N]: through each bogie's secondary, each wheelset's primary, and on each
        wheelset's rails (its weight included)."""
        g = 9.81
        secondary = 0.5 * self.car_body.mass * g
        primary = 0.5 * (self.bogie.mass * g + secondary)
        return {"secondary": secondary, "primary": primary, "axle": self.wheelset.mass * g + primary}

    def wheelset_view(self):
        """The wheelset model's config of one of the vehicle's wheelsets (its contact options,
        profiles, track, events; its axle load the static one), which builds the contact tables
        and the contact block of the parameter array."""
        from railwear.wheelset.config import WheelsetRunConfig

        w = self.wheelset
        return WheelsetRunConfig(
            wheelset=WheelsetSection(mass=w.mass, yaw_inertia=w.yaw_inertia, spin_inertia=w.spin_inertia,
                                     contact_half_distance=w.contact_half_distance, nominal_radius=w.nominal_radius,
                                     axle_load=self.static_loads()["axle"], spin_dof=w.spin_dof,
                                     lateral_stiffness=self.primary.lateral_stiffness,
                                     yaw_stiffness=self.primary.yaw()[0]),
            profiles=self.profiles, normal=self.normal, creep=self.creep, track=self.track, events=self.events,
            inner=self.inner, simulation=self.simulation, base_directory=self.base_directory)


def build_vehicle_config(data: dict, source: str = "config", base_directory="") -> VehicleRunConfig:
    """Validate a nested dict; raise ConfigError naming the key, the value and what is allowed."""
    return VehicleRunConfig.build(data, source, base_directory)


def load_vehicle_config(path) -> VehicleRunConfig:
    """Read and validate a vehicle TOML config (raises ConfigError naming key and value)."""
    return VehicleRunConfig.load(path)
