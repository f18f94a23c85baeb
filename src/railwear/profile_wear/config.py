"""Run configuration of profile wear (``railwear profile-wear CONFIG``), SI units unless a key
says otherwise (``_km``, ``_mm``).

Sections:

- ``[model] name = "wheelset"`` and the wheelset model's ``[wheelset]``, ``[profiles]``,
  ``[normal]``, ``[creep]``, ``[events]``, ``[inner]`` (:mod:`railwear.wheelset.config`);
  ``[profiles]`` also gives the starting profiles (S1002/UIC60 or files) and the table grid;
- ``[simulation_set]``: the collection settings and the cases (:mod:`railwear.wear.simulation_set`);
- ``[wear]``: the local wear law by name and its parameters, ``scale`` (calibration factor,
  default 1), the update's smoothing length and node spacing, the rail traffic;
- ``[outer]``: the outer scheme and step control in mileage, the final mileage and the
  reprofiling limits.

Every key has a default except the cases; unknown keys and bad values raise ``ConfigError``
naming the file, the key, the value and what is allowed (:func:`load_profile_wear_config`).
"""

from __future__ import annotations

from pathlib import Path
from typing import ClassVar, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from railwear.strict_values import STRICT_VALUES

from railwear.wheelset.config import (ConfigFile, CreepSection, EventsSection, NormalSection, ProfilesSection,
                                      WheelsetInnerSection, WheelsetModelSection, WheelsetSection)
from railwear.vehicle.config import (BogieSection, CarBodySection, PrimarySection, SecondarySection,
                                     TrackFlexibilitySection, VehicleModelSection, VehicleSection,
                                     VehicleWheelsetSection)
from railwear.wear.simulation_set import SimulationSetSection

__all__ = ["OuterSection", "ProfileWearConfig", "VehicleProfileWearConfig", "WearSection",
           "build_profile_wear_config", "config_class", "load_profile_wear_config"]


class _Section(BaseModel):
    model_config = ConfigDict(extra="forbid", **STRICT_VALUES)  # strict, finite values (railwear.strict_values)


class WearSection(_Section):
    """[wear]: local wear law, calibration and the profile update."""

    law: Literal["usfd", "archard", "frictional-energy", "mild-severe"] = "usfd"
    parameters: dict = Field(default_factory=dict, description="the law's parameters (railwear.wear.profile_collection.make_wear_law)")
    scale: float = Field(1.0, gt=0, description="calibration factor multiplying the wear law [-]")
    smoothing_length: float = Field(1.0e-3, ge=0, le=0.02, description="Gaussian smoothing of the depth, standard deviation [m]")
    node_spacing: float = Field(0.2e-3, ge=2e-5, le=2e-3, description="arc-length spacing of the wear grids [m]")
    rail_passages_per_km: float = Field(1.0, ge=0, description="wheel passages per side over the simulated rail section per km of mileage [1/km]")
    fastsim_cells: int = Field(20, ge=4, le=100, description="FASTSIM cells per strip and strips of the wear patch")
    wheel_profiles: Literal["per-wheelset", "shared"] = Field(
        "per-wheelset", description="vehicle: every wheelset wears its own wheel pair, or one pair stands for all "
                                    "(the mean of the wheelsets' wear)")

    @model_validator(mode="after")
    def _law_and_parameters(self):
        """The law is built here once, so that a bad parameter stops the config on loading (exit 2)
        and not a case in the run."""
        from railwear.wear.laws import WearLawInputError
        from railwear.wear.profile_collection import make_wear_law

        try:
            make_wear_law(self.law, **self.parameters)
        except WearLawInputError as exc:
            raise ValueError(f"{exc} ([wear.parameters])") from None
        return self


class OuterSection(_Section):
    """[outer]: outer scheme, step control in mileage, end and reprofiling limits."""

    scheme: Literal["heun", "euler"] = "heun"
    max_depth: float = Field(1.0e-4, gt=0, le=2e-3, description="largest nodal depth per step, of the depth that depth_control names [m]")
    depth_control: Literal["collected", "applied"] = Field(
        "collected", description="which depth max_depth (and tolerance) bound: 'collected', the collected nodal "
        "increment before the update smooths it, or 'applied', the increment smoothed as the update smooths it "
        "([wear] smoothing_length), i.e. the depth the profile moves by")
    tolerance: float | None = Field(None, gt=0, description="error control: depth norm of Heun's embedded error per step [m] (none: max depth only)")
    first_step_km: float | None = Field(None, gt=0, description="first step [km] (default: from max_depth and the first rates)")
    min_step_km: float = Field(1.0, gt=0, description="smallest step [km]")
    max_step_km: float = Field(1.0e5, gt=0, description="largest step [km]")
    final_mileage_km: float = Field(1.0e5, gt=0, description="stop at this mileage [km]")
    max_steps: int = Field(500, ge=1, description="stop after this many outer steps")
    # Bounds around EN 15313's limits (Sd 22-33 mm, Sh up to 36 mm, qR at least 6.5 mm), so that a
    # limit typed in m (qR 0.0065) is refused with the unit hint instead of never triggering.
    min_flange_thickness_mm: float | None = Field(None, ge=10.0, le=40.0,
                                                  description="reprofiling limit: Sd below this (10..40 mm) [mm]")
    max_flange_height_mm: float | None = Field(None, ge=20.0, le=50.0,
                                               description="reprofiling limit: Sh above this (20..50 mm) [mm]")
    min_qr_mm: float | None = Field(None, ge=1.0, le=20.0, description="reprofiling limit: qR below this (1..20 mm) [mm]")
    max_equivalent_conicity: float | None = Field(None, gt=0, description="limit: EN 15302 conicity at 3 mm above this [-]")

    @model_validator(mode="after")
    def _steps(self):
        if self.min_step_km > self.max_step_km:
            raise ValueError(f"min_step_km {self.min_step_km} must not exceed max_step_km {self.max_step_km}")
        return self


def _profiles_to_wear(config):
    if config.profiles.kind == "conical":
        raise ValueError("profiles.kind 'conical' has no profiles to wear; use 'standard' or 'files'")
    if config.profiles.kind == "files" and not (config.profiles.wheel_file and config.profiles.rail_file):
        raise ValueError("profiles.kind 'files' needs profiles.wheel_file and profiles.rail_file")
    return config


class ProfileWearConfig(ConfigFile):
    """The whole profile-wear run (module docstring)."""

    MODEL_HINT: ClassVar[str] = "profile wear runs the wheelset or the vehicle model"

    model: WheelsetModelSection = WheelsetModelSection()
    wheelset: WheelsetSection = WheelsetSection()
    profiles: ProfilesSection = ProfilesSection()
    normal: NormalSection = NormalSection()
    creep: CreepSection = CreepSection()
    events: EventsSection = EventsSection(enabled=False)
    inner: WheelsetInnerSection = WheelsetInnerSection()
    simulation_set: SimulationSetSection
    wear: WearSection = WearSection()
    outer: OuterSection = OuterSection()

    _profiles = model_validator(mode="after")(_profiles_to_wear)

    @model_validator(mode="after")
    def _case_loads_carry_the_wheelset(self):
        # a case's axle_load replaces [wheelset] axle_load without its check (model_copy does not validate)
        weight = self.wheelset.mass * 9.81
        for i, case in enumerate(self.simulation_set.cases):
            if case.torque is not None:
                raise ValueError(f"simulation_set.cases.{i}.torque (case {case.name!r}): the wheelset model turns its "
                                 "wheelset at forced spin and takes no torque; use [model] name = \"vehicle\"")
            if case.axle_load is not None and case.axle_load < weight:
                raise ValueError(f"simulation_set.cases.{i}.axle_load ({case.axle_load} N, case {case.name!r}) must be "
                                 f"at least the wheelset's weight m g = {weight:.6g} N")
        return self


class WheelsetProfilesSection(_Section):
    """[[wheelset_profiles]] (vehicle, ``[profiles] kind = "files"``): one wheelset's own measured
    wheels, in the order of the wheelsets (1 = leading)."""

    wheel_file: str = Field(..., min_length=1, description="the left wheel's profile file, path relative to the config")
    wheel_file_right: str | None = Field(None, description="the right wheel's (default: wheel_file)")
    wheel_flange_back_y: float | None = Field(None, ge=-0.3, le=0.3, description="flange back position in these "
                                              "files (default: [profiles] wheel_flange_back_y) [m]")


class VehicleProfileWearConfig(ConfigFile):
    """Profile wear of a vehicle (``[model] name = "vehicle"``): the vehicle model's sections
    (:mod:`railwear.vehicle.config`) instead of the wheelset's, the same ``[simulation_set]``,
    ``[wear]`` and ``[outer]``. ``[wear] wheel_profiles``: every wheelset its own wheel pair
    (default) or one pair shared by all."""

    MODEL_NAME: ClassVar[str] = "vehicle"
    MODEL_HINT: ClassVar[str] = "profile wear runs the wheelset or the vehicle model"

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
    events: EventsSection = EventsSection(enabled=False)
    inner: WheelsetInnerSection = WheelsetInnerSection()
    simulation_set: SimulationSetSection
    wear: WearSection = WearSection()
    outer: OuterSection = OuterSection()

    wheelset_profiles: list[WheelsetProfilesSection] | None = None

    _profiles = model_validator(mode="after")(_profiles_to_wear)

    @model_validator(mode="after")
    def _wheelset_profiles(self):
        given = self.wheelset_profiles
        if given is None:
            return self
        n = 2 * self.vehicle.bogies
        if len(given) != n:
            raise ValueError(f"wheelset_profiles has {len(given)} entries; the vehicle has {n} wheelsets (1 = leading)")
        if self.profiles.kind != "files":
            raise ValueError("wheelset_profiles needs [profiles] kind = \"files\" (the rails' files: rail_file, "
                             "rail_file_right)")
        if self.wear.wheel_profiles == "shared":
            raise ValueError("wheelset_profiles gives every wheelset its own wheels: [wear] wheel_profiles = "
                             "\"shared\" cannot hold them")
        return self

    @model_validator(mode="after")
    def _cases_for_a_vehicle(self):
        for i, case in enumerate(self.simulation_set.cases):
            if case.axle_load is not None:
                raise ValueError(f"simulation_set.cases.{i}.axle_load (case {case.name!r}): a vehicle's axle loads come "
                                 "from its masses; set [car_body] mass (or [bogie] / [wheelset] mass) instead")
        return self

    @property
    def n_wheelsets(self) -> int:
        return 2 * self.vehicle.bogies

    @property
    def shared_wheels(self) -> bool:
        return self.wear.wheel_profiles == "shared"


def config_class(data: dict):
    """The profile-wear config class of a TOML dict: by ``[model] name`` (default wheelset)."""
    model = data.get("model", {})
    if isinstance(model, dict) and model.get("name") == "vehicle":
        return VehicleProfileWearConfig
    return ProfileWearConfig


def build_profile_wear_config(data: dict, source: str = "config", base_directory: str | Path = ""):
    """Validate a nested dict; raise ConfigError naming the source, key, value and what is allowed."""
    return config_class(data).build(data, source, base_directory)


def load_profile_wear_config(path: str | Path):
    """Read and validate a profile-wear TOML config (ConfigError naming the key and value):
    :class:`ProfileWearConfig` or, with ``[model] name = "vehicle"``,
    :class:`VehicleProfileWearConfig`."""
    from railwear.io.config import ConfigError, read_toml

    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"{path}: no such config file")
    data = read_toml(path)
    return config_class(data).build(data, source=str(path), base_directory=path.parent)
