"""The profile-wear run: Knothe's loop on wheel and rail profiles, slow time = mileage [km].

One outer evaluation at a profile state (:class:`railwear.profiles.wear_state.ProfilePairState`):

1. **geometry side**: contact tables of the current profiles over the config's shift grid
   (:func:`railwear.geometry.wear_geometry.contact_geometry`, exactly mirror-symmetric for a
   mirror-symmetric pair), packed for the wheelset kernel
   (:func:`railwear.geometry.tables.pack_contact_tables`); Sd, Sh, qR of both wheels and the
   EN 15302 equivalent conicity at 3 mm from the same tables;
2. **vehicle side**: one wear collection per case of the simulation set
   (:func:`railwear.profile_wear.collect.collect_case`; serially or one Dask task per case);
3. the rates per km of mileage: the weighted sum over the cases (weights = share of the
   mileage), wheels [m/km] as collected, rails times ``[wear] rail_passages_per_km``.

The outer step (:meth:`ProfileWearRun.outer_scheme`: a trial scheme of
:mod:`railwear.integrate.outer` under the controllers of :mod:`railwear.integrate.step_control`,
joined by :class:`railwear.integrate.outer.ControlledScheme`): Heun (or Euler) on the nodal depths, the step limited by ``[outer] max_depth`` (and by Heun's embedded error when
``[outer] tolerance`` is set), landing on ``final_mileage_km``. After every accepted step the
state is worn (smoothing, area-exact normal move, re-meshing), re-tabulated and measured; the
run stops at the final mileage, at the first reprofiling limit crossed (its mileage linearly
interpolated between the two steps around the crossing), after ``max_steps`` steps, or when a
collection fails (an event or the integrator).

The driver is the disk's: :class:`ProfileWearRun` is an
:class:`railwear.evolution.outer_driver.OuterDriver` (the march of
:func:`railwear.integrate.outer.march` with the schemes and step controllers of
:mod:`railwear.integrate.outer` and :mod:`railwear.integrate.step_control` on
:class:`ProfileSpace`) whose record is the profiles' own: one journal file per accepted step,
written under a temporary name and renamed, so a killed run keeps every finished step;
``--resume`` continues from the last file and gives the same bits as an uninterrupted run.
"""

from __future__ import annotations

import json
import math
import os
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import xarray as xr

from railwear.evolution.outer_driver import OuterDriver
from railwear.profiles.vehicle_state import state_from_dict
from railwear.profiles.wear_state import PROFILE_NAMES, ProfilePairState, WearUpdateSettings

__all__ = ["CaseMapVehicle", "Evaluation", "ProfileWearRun", "RunEnd", "cases_with_own_track", "contact_tables",
           "dask_map", "serial_map", "track_of", "with_track",
           "state_measures", "summary_of", "tables_and_measures", "worn_state"]

RESULTS_FILE = "results.nc"
SUMMARY_FILE = "summary.json"
RUN_FILE = "run.json"
LIMIT_KEYS = {
    "flange_thickness": ("min_flange_thickness_mm", "flange_thickness_mm", -1),
    "flange_height": ("max_flange_height_mm", "flange_height_mm", +1),
    "qr": ("min_qr_mm", "qr_mm", -1),
    "equivalent_conicity": ("max_equivalent_conicity", "equivalent_conicity", +1),
}


class ProfileWearError(RuntimeError):
    """A profile-wear run that cannot go on (a failed collection, a bad run directory)."""


def serial_map(function, *iterables) -> list:
    """Run the cases one after the other in this process."""
    return [function(*args) for args in zip(*iterables)]


def _call_with_shared(function, shared: bytes, own: tuple):
    """Run ``function`` on the arguments ``own`` with the shared ones (pickled in ``shared``) put
    back; returns (result, wall time [s])."""
    import pickle

    t0 = time.perf_counter()
    values = pickle.loads(shared)
    result = function(*(values[i] if i in values else a for i, a in enumerate(own)))
    return result, time.perf_counter() - t0


def dask_map(client):
    """A map over a Dask client: one task per case, gathered in case order.

    An argument that is the same object for every task (the config, state and tables of an
    evaluation) is pickled once here and travels as bytes: Dask handles bytes faster than an
    xarray Dataset (about 9 ms less per evaluation of 4 cases, measured on 2 workers). The tasks
    go to the scheduler in one ``client.map`` (one message, not one per case), longest first by
    the times their positions took in the previous call of the same function and length (the
    cases of a set keep their order): ``client.map`` gives its tasks priorities in the order of
    its arguments, so the workers take the longest first and finish closer together. The order
    changes nothing in the results."""
    import pickle

    last: dict = {}  # (function name, n) -> wall times [s] of the previous call, per position

    def run(function, *iterables):
        columns = [list(c) for c in iterables]
        n = min((len(c) for c in columns), default=0)
        shared = {i: c[0] for i, c in enumerate(columns) if n > 1 and all(x is c[0] for x in c[:n])}
        blob = pickle.dumps(shared, protocol=pickle.HIGHEST_PROTOCOL)
        own = [tuple(None if i in shared else c[k] for i, c in enumerate(columns)) for k in range(n)]
        tag = (getattr(function, "__qualname__", repr(function)), n)
        times = last.get(tag, [0.0] * n)
        order = sorted(range(n), key=lambda k: -times[k])
        futures = client.map(_call_with_shared, [function] * n, [blob] * n, [own[k] for k in order], pure=False)
        done = [None] * n
        for k, value in zip(order, client.gather(futures)):
            done[k] = value
        last[tag] = [t for _, t in done]
        return [r for r, _ in done]

    return run


CLAMPED_DEPTH_FACTOR = 10.0  # [-] see ProfileSpace


class ProfileSpace:
    """How the outer schemes of :mod:`railwear.integrate.outer` move a profile state: rates are
    dicts of nodal rates [m/km] per profile, increments dicts of nodal depths [m].

    ``heun``: the scheme's Euler move makes Heun's predictor; the last one is kept as
    ``predicted``, so that the run evaluates it without the measures (they are not recorded).

    ``max_depth`` [m] and ``min_step_km`` [km] (the controller's): a move at the smallest step
    that is more than :data:`CLAMPED_DEPTH_FACTOR` times the max depth stops the run
    (:class:`railwear.integrate.outer.OuterStepError`): the controller accepts any step at its
    lower bound, and such a move is a wear rate far beyond the step control (e.g. a wrong
    ``[wear] scale``), not wear to apply."""

    def __init__(self, heun: bool = False, update=None, max_depth: float | None = None,
                 min_step_km: float | None = None, smooth=None):
        self.heun = heun
        self.update = update or worn_state
        self.predicted = None
        self.max_depth, self.min_step_km = max_depth, min_step_km
        self.smooth = smooth  # the depth the controller judges (AppliedDepthControl), None: as collected

    def _check(self, increment: dict, step_km: float) -> None:
        if self.max_depth is None or self.min_step_km is None or step_km > self.min_step_km * (1 + 1e-12):
            return
        if self.smooth is not None:
            increment = self.smooth(increment)
        depth = max((float(np.max(np.abs(v))) for v in increment.values() if np.size(v)), default=0.0)
        if depth > CLAMPED_DEPTH_FACTOR * self.max_depth:
            from railwear.integrate.outer import OuterStepError

            raise OuterStepError(
                f"the wear rates ask for outer steps below [outer] min_step_km = {self.min_step_km:g} km: a step of "
                f"{step_km:g} km moves a profile by {depth * 1e3:.4g} mm, {depth / self.max_depth:.3g} times [outer] "
                f"max_depth = {self.max_depth * 1e3:g} mm; check [wear] scale and [wear.parameters] (the units of the "
                "law's coefficients), or lower min_step_km")

    def euler(self, state: ProfilePairState, rates: dict, step_km: float) -> ProfilePairState:
        """``state.advanced(rates, step_km)``, through the update hook."""
        increment = {k: np.asarray(v, dtype=float) * step_km for k, v in rates.items()}
        self._check(increment, step_km)
        new = self.update(state, increment, step_km)
        if self.heun:
            self.predicted = new
        return new

    def apply(self, state: ProfilePairState, increment: dict, step_km: float) -> ProfilePairState:
        self._check(increment, step_km)
        return self.update(state, increment, step_km)

    @staticmethod
    def combine(function, a: dict, b: dict) -> dict:
        return {k: function(a[k], b[k]) for k in a}


class AppliedDepthControl:
    """A step controller of :mod:`railwear.integrate.step_control` (``inner``) judging the depth the
    profile update applies instead of the collected one (``[outer] depth_control = "applied"``).

    :meth:`railwear.profiles.wear_state.WearingProfile.worn` smooths the collected nodal depth with
    a Gaussian of ``[wear] smoothing_length`` along the arc length before it moves the nodes
    (:func:`railwear.profiles.wear_state.smooth_depth`), so a collected band narrower than the
    smoothing length (the flange root's two-point contact: 2-3 mm) moves the profile by a fraction
    of its collected peak. Here the rates, increments and error estimates the controller sees are
    smoothed by the same function on the grids of the state the step starts from (``smooth``:
    dict of depths -> dict of smoothed depths), so ``max_depth`` bounds the largest nodal move of
    the profile (before the update's curvature correction, which changes a 0.1-mm move by less
    than 1e-6 m on S1002 and UIC60). Everything else (bounds, growth, retries) is ``inner``'s."""

    def __init__(self, inner, smooth):
        self.inner, self.smooth = inner, smooth
        self.min_step_km, self.max_step_km = inner.min_step_km, inner.max_step_km

    def _s(self, depths):
        return depths if depths is None or not isinstance(depths, dict) else self.smooth(depths)

    def propose(self, rates, last_step_km=None) -> float:
        return self.inner.propose(self._s(rates), last_step_km)

    def decide(self, step_km, increment=None, rates_next=None, error=None):
        return self.inner.decide(step_km, self._s(increment), self._s(rates_next), self._s(error))

    def first(self, step_km: float, rates=None) -> float:
        return self.inner.first(step_km, self._s(rates))

    def on_stop(self, step_km: float, info):
        return self.inner.on_stop(step_km, info)

    def judge(self, step_km: float, trial):
        from railwear.integrate.outer import Decision

        d = self.decide(step_km, trial.increment, None, trial.error)
        return Decision(d.accepted, d.next_step_km, d.reason)


def smoothed_depths(state, depths: dict) -> dict:
    """``depths`` [m] per profile smoothed as ``state``'s update smooths them (the profile's own
    node spacing and ``smoothing_length``): the depth the update would move each node by."""
    from railwear.profiles.wear_state import smooth_depth

    out = {}
    for k, v in depths.items():
        profile = state[k]
        out[k] = smooth_depth(np.asarray(v, dtype=float), profile.spacing, profile.settings.smoothing_length)
    return out


class CaseMapVehicle:
    """The vehicle side in this process or on Dask: one
    :func:`railwear.profile_wear.collect.collect_case` per case through ``map_cases``
    (:func:`serial_map` or :func:`dask_map`).

    The vehicle-side contract (what :class:`ProfileWearRun` calls): ``vehicle(config, index,
    state, packed, table) -> list[CaseCollection]`` in the order of the config's cases, for
    evaluation number ``index`` (0, 1, 2, ... over the run, counted across a resume) on the
    contact tables ``packed``/``table`` of ``state``'s current profiles. A failed case comes
    back with status ``event`` or ``failure``, not as an exception."""

    def __init__(self, map_cases=None):
        self.map_cases = map_cases or serial_map

    def __call__(self, config, index: int, state, packed, table) -> list:
        from railwear.profile_wear.collect import collect_case

        cases = config.simulation_set.cases
        n = len(cases)
        nominal = track_of(config, None)
        if all(track_of(config, c) == nominal for c in cases):
            return list(self.map_cases(collect_case, [config] * n, cases, [state] * n, [packed] * n, [table] * n))
        # cases on another gauge or rail inclination: each distinct track gets its own config and
        # contact tables of the same profiles (the wheel and rail grids are the bodies' own frames,
        # so the wear lands on the same nodes)
        own = {nominal: (config, packed, table)}
        for track in sorted({track_of(config, c) for c in cases} - {nominal}):
            on_track = with_track(config, track)
            t, k, _ = contact_tables(state, on_track, self.map_cases)
            own[track] = (on_track, k, t)
        per_case = [own[track_of(config, c)] for c in cases]
        return list(self.map_cases(collect_case, [p[0] for p in per_case], cases, [state] * n,
                                   [p[1] for p in per_case], [p[2] for p in per_case]))


def track_of(config, case) -> tuple[float, float]:
    """(gauge [m], rail inclination [-]) of a case: its own, else ``[profiles]``'s (``case`` None: those)."""
    p = config.profiles
    if case is None:
        return p.gauge, p.inclination
    return (p.gauge if case.gauge is None else case.gauge,
            p.inclination if case.inclination is None else case.inclination)


def with_track(config, track: tuple[float, float]):
    """The config with ``[profiles] gauge, inclination`` = ``track`` (a case's own contact tables)."""
    gauge, inclination = track
    return config.model_copy(update={"profiles": config.profiles.model_copy(
        update={"gauge": gauge, "inclination": inclination})})


def cases_with_own_track(config) -> list[str]:
    """Names of the cases whose gauge or rail inclination is not ``[profiles]``'s."""
    nominal = track_of(config, None)
    return [c.name for c in config.simulation_set.cases if track_of(config, c) != nominal]


@dataclass
class Evaluation:
    """The outer right-hand side at one state: rates [m/km] and law-area rates [m^2/km] per
    profile, the per-case collections, the tables and the measures of the state (for a Heun
    predictor only ``retabulation_s``)."""

    rates: dict
    law_rates: dict
    cases: list
    table: xr.Dataset
    measures: dict
    failure: str = ""  # why a case could not be collected ("" when all were)

    @property
    def converged(self) -> bool:
        return all(c.converged for c in self.cases)

    @property
    def outcome(self):
        """FAILURE (stops the march) when a case failed, else CONVERGED or NOT_CONVERGED."""
        from railwear.outcome import Outcome

        if self.failure:
            return Outcome.failure(self.failure)
        return Outcome.converged() if self.converged else Outcome.not_converged()


@dataclass
class RunEnd:
    status: str
    message: str
    mileage_km: float
    limit: str | None = None
    mileage_to_limit_km: float | None = None
    steps: int = 0
    collections: int = 0
    wall_time_s: float = 0.0
    extra: dict = field(default_factory=dict)


def _atomic_write(path: Path, text: str) -> None:
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "w") as handle:
        handle.write(text)
    os.replace(tmp, path)


def geometry_options(config):
    """:class:`railwear.geometry.wear_geometry.GeometryOptions` of a profile-wear config."""
    from railwear.geometry.wear_geometry import GeometryOptions

    p = config.profiles
    return GeometryOptions(gauge=p.gauge, flange_back=p.flange_back, radius=config.wheelset.nominal_radius,
                           inclination=p.inclination, shift_min=-p.shift_limit, shift_max=p.shift_limit,
                           shift_step=p.shift_step)


def per_wheelset(config) -> bool:
    """True for a vehicle whose wheelsets wear their own wheels (the state is a
    :class:`railwear.profiles.vehicle_state.VehicleProfileState`)."""
    return config.model.name == "vehicle" and not config.shared_wheels


def initial_state(config):
    """The starting profiles of the config (standard names or files): the four of a pair, or on a
    vehicle with its own wheels per wheelset, every wheelset's pair on the shared rails."""
    from railwear.geometry.wear_geometry import pair_state_from_sources

    p = config.profiles
    settings = WearUpdateSettings(smoothing_length=config.wear.smoothing_length, node_spacing=config.wear.node_spacing)
    if p.kind == "files":
        sides = p.read_side_files(config.resolve)
        pair = pair_state_from_sources(sides["wheel_left"], sides["rail_left"], wheel_right=sides["wheel_right"],
                                       rail_right=sides["rail_right"], settings=settings)
    else:
        pair = pair_state_from_sources(p.wheel, p.rail, settings=settings)
    if per_wheelset(config):
        from railwear.profiles.vehicle_state import VehicleProfileState
        from railwear.profiles.wear_state import WearingProfile

        own = getattr(config, "wheelset_profiles", None)
        if not own:
            return VehicleProfileState.of_pair(pair, config.n_wheelsets)
        pairs = []
        for i, entry in enumerate(own, start=1):
            key = f"wheelset_profiles.{i - 1}"
            left = p._wheel(config.resolve(entry.wheel_file), f"{key}.wheel_file", entry.wheel_flange_back_y)
            right = left if entry.wheel_file_right is None else p._wheel(
                config.resolve(entry.wheel_file_right), f"{key}.wheel_file_right", entry.wheel_flange_back_y)
            wl = WearingProfile.start(left, settings)
            wr = wl if right is left else WearingProfile.start(right, settings)
            pairs.append(ProfilePairState({"wheel_left": wl, "wheel_right": wr, "rail_left": pair["rail_left"],
                                           "rail_right": pair["rail_right"]}, 0.0))
        return VehicleProfileState(tuple(pairs))
    return pair


MIRROR_TOLERANCE = 1e-12  # [m] left and right nodes this close count as one profile


def _nearly_mirror_symmetric(state, options, exact) -> bool:
    """Like :func:`railwear.geometry.wear_geometry.is_mirror_symmetric`, but nodes that agree
    to :data:`MIRROR_TOLERANCE` count as equal: a symmetric set wears the two sides by depths that
    agree to round-off only (the kernel evaluates the two wheels in different orders), and
    without the mirror the contact search's own left/right disagreement (~1.5e-8 m) would
    break the symmetry far above round-off. The mirrored table then differs from the exact one by
    about the node difference."""
    if exact(state, options):
        return True
    y = options.shifts()
    if not np.allclose(y, -y[::-1], rtol=0.0, atol=1e-15):
        return False
    for body in ("wheel", "rail"):
        a, b = state[f"{body}_left"].profile, state[f"{body}_right"].profile
        if a.y.shape != b.y.shape or max(np.max(np.abs(a.y - b.y)), np.max(np.abs(a.z - b.z))) > MIRROR_TOLERANCE:
            return False
    return True


def _pair_tables(pair, config):
    return contact_tables(pair, config)[:2]


def contact_tables(state, config, map_pairs=None) -> tuple[xr.Dataset, np.ndarray, float]:
    """Contact tables of the state (mirror-symmetric for a symmetric pair), packed for the
    wheelset kernel, and the wall time they took [s]. A vehicle state: every wheelset's tables,
    the Dataset along a ``wheelset`` dimension (1 = leading) and the packed tables end to end
    (:func:`railwear.geometry.tables.stack_contact_tables`, read by the vehicle kernel); the
    pairs' tables through ``map_pairs`` (:func:`serial_map`, default, or :func:`dask_map`: one
    task per wheelset, the same bits)."""
    if hasattr(state, "pairs"):
        from railwear.geometry.tables import stack_contact_tables

        t0 = time.perf_counter()
        n = len(state.pairs)
        parts = (map_pairs or serial_map)(_pair_tables, list(state.pairs), [config] * n)
        table = xr.concat([t for t, _ in parts], dim="wheelset", coords="minimal", compat="override")
        table = table.assign_coords(wheelset=np.arange(1, len(parts) + 1))
        return table, stack_contact_tables([k for _, k in parts]), time.perf_counter() - t0
    from railwear.geometry.tables import pack_contact_tables
    from railwear.geometry.wear_geometry import contact_geometry, is_mirror_symmetric, mirror_table
    from railwear.geometry.wheelset import check_contacts_inside

    o = geometry_options(config)
    t0 = time.perf_counter()
    geometry = contact_geometry(state, o)
    table = geometry.table(o.shifts())
    check_contacts_inside(geometry, table, config.profiles.profile_names(config.resolve),
                          remedy="give a longer profile or a smaller [profiles] shift_limit")
    if _nearly_mirror_symmetric(state, o, is_mirror_symmetric):
        table = mirror_table(table)
    # the elastic contact needs branches that follow their candidates (railwear.geometry.tables)
    packed = pack_contact_tables(table, geometry, youngs_modulus=config.normal.youngs_modulus,
                                 poisson=config.normal.poisson,
                                 branches="continuous" if config.normal.contact == "elastic" else "ordered")
    return table, packed, time.perf_counter() - t0


def tables_and_measures(state: ProfilePairState, config, measures: bool = True,
                        map_pairs=None) -> tuple[xr.Dataset, np.ndarray, dict]:
    """The default geometry side: :func:`contact_tables` and, with ``measures``, the
    :func:`state_measures` (without: only ``retabulation_s`` [s]; a Heun predictor's measures
    are not recorded). ``map_pairs``: how a vehicle's wheelsets get their tables (the run's
    case map: on Dask, one task per wheelset)."""
    table, packed, seconds = contact_tables(state, config, map_pairs)
    return table, packed, state_measures(state, table, config, seconds) if measures else {"retabulation_s": seconds}


def state_measures(state, table: xr.Dataset, config, retabulation_s: float = math.nan) -> dict:
    """Sd, Sh, qR [mm] of both wheels and the EN 15302 equivalent conicity of ``table`` (the
    contact tables of ``state``), with ``retabulation_s`` [s] the time the tables took.
    A vehicle state: the sides keyed ``wheelset{i}_left`` / ``_right`` and the conicity a dict
    over ``wheelset{i}``."""
    if hasattr(state, "pairs"):
        out: dict = {"retabulation_s": retabulation_s, "equivalent_conicity": {}}
        for i, pair in enumerate(state.pairs, start=1):
            own = state_measures(pair, table.sel(wheelset=i, drop=True), config)
            for key in ("flange_thickness_mm", "flange_height_mm", "qr_mm"):
                out.setdefault(key, {}).update({f"wheelset{i}_{s}": v for s, v in own[key].items()})
            out["equivalent_conicity"][f"wheelset{i}"] = own["equivalent_conicity"]
        return out
    from railwear.analysis.conicity import ConicityError, conicity_from_table
    from railwear.profiles.measures import wheel_measures_fast
    from railwear.profiles.profile import ProfileError

    o = geometry_options(config)
    measures: dict = {"retabulation_s": retabulation_s}
    keys = ("flange_thickness_mm", "flange_height_mm", "qr_mm")
    for key in keys:
        measures[key] = {}
    for side in ("left", "right"):
        try:
            vals = tuple(1e3 * v for v in wheel_measures_fast(state[f"wheel_{side}"].profile))
        except (ProfileError, ValueError):
            vals = (math.nan,) * 3
        for key, v in zip(keys, vals):
            measures[key][side] = float(v)
    try:
        measures["equivalent_conicity"] = float(conicity_from_table(table, o.conicity_amplitude))
    except ConicityError:
        measures["equivalent_conicity"] = math.nan
    return measures


def worn_state(state: ProfilePairState, depths: dict, distance_km: float) -> ProfilePairState:
    """The default profile update: ``state.worn(depths, distance_km)`` (depths [m] per profile,
    distance [km])."""
    return state.worn(depths, distance_km)


class ProfileWearRun(OuterDriver):
    """One profile-wear run (module docstring): the profiles' recorder on the shared loop
    (:class:`railwear.evolution.outer_driver.OuterDriver`). ``directory``: the run directory (journal,
    results.nc, summary.json) or None for a run in memory; ``map_cases``: :func:`serial_map`
    (default) or :func:`dask_map`, or instead ``vehicle``, any callable with the contract of
    :class:`CaseMapVehicle` (e.g. a partner over the file exchange); ``geometry(state, config,
    measures=True) -> (table, packed, measures)`` the geometry side (default
    :func:`tables_and_measures`; ``measures=False`` for a Heun predictor, whose measures are not
    recorded; ``measures`` may also come back as a future, anything with ``result()``, which is
    waited for after the vehicle side: the measures then run while the cases do);
    ``update(state, depths, distance_km) -> state`` the profile update (default
    :func:`worn_state`, i.e. ``state.worn(depths, distance_km)``; depths [m] per profile);
    ``progress(step, mileage_km, max_depth_mm)`` is called after every accepted step."""

    def __init__(self, config, directory: str | Path | None = None, map_cases=None, progress=None,
                 vehicle=None, geometry=None, update=None):
        self.config = config
        self.directory = None if directory is None else Path(directory)
        self.vehicle = vehicle or CaseMapVehicle(map_cases)
        if geometry is None and map_cases is not None and vehicle is None:
            import functools

            # the wheelsets' tables on the cases' workers too (the same pure function, the same bits)
            geometry = functools.partial(tables_and_measures, map_pairs=map_cases)
        self.geometry = geometry or tables_and_measures
        self.update = update or worn_state
        self.space = ProfileSpace()  # replaced by outer_scheme()
        self.progress = progress
        self.collections = 0
        self.evaluations = 0
        self.entries: list[dict] = []
        self.weights = config.simulation_set.weights

    # ------------------------------------------------------------------ the right-hand side
    def evaluate(self, state: ProfilePairState, accepted: bool = True) -> Evaluation:
        """The right-hand side at ``state``; ``accepted=False`` for a Heun predictor (no measures)."""
        table, packed, measures = self.geometry(state, self.config, measures=accepted)
        results = self.vehicle(self.config, self.evaluations, state, packed, table)
        if callable(getattr(measures, "result", None)):
            measures = measures.result()
        self.evaluations += 1
        self.collections += len(results)
        bad = [r for r in results if r.status in ("event", "failure")]
        if bad:
            first = bad[0]
            why = first.message or first.status
            named = why if why.startswith(f"case {first.name!r}") else f"case {first.name!r}: {first.status}: {why}"
            return Evaluation({}, {}, list(results), table, measures, named)
        passages = self.config.wear.rail_passages_per_km
        rates = {k: np.zeros(state[k].n) for k in state.names}
        law = {k: 0.0 for k in state.names}
        for w, r in zip(self.weights, results):
            for k in state.names:
                f = 1.0 if k.startswith("wheel") else passages
                rates[k] = rates[k] + (w * f) * r.depth[k]
                law[k] += w * f * r.law_area[k]
        return Evaluation(rates, law, list(results), table, measures)

    # ------------------------------------------------------------------ journal
    def _entry(self, index, state, previous, evaluation, law_areas, step_km, next_step_km, rejected, collections):
        record = state.step_record(previous, law_areas, evaluation.measures)
        return {
            "index": index, "state": state.to_dict(), "record": record.to_dict(data="list"),
            "step_km": step_km, "next_step_km": next_step_km, "rejected": rejected, "collections": collections,
            "evaluations": self.evaluations,
            "rates": {k: v.tolist() for k, v in evaluation.rates.items()}, "law_rates": evaluation.law_rates,
            "measures": {k: v for k, v in evaluation.measures.items()},
            "cases": [{"name": c.name, "depth": {k: np.asarray(v).tolist() for k, v in c.depth.items()},
                       "law_area": c.law_area, "window_s": c.window, "converged": c.converged, "status": c.status,
                       "message": c.message, "changes": c.changes, "samples": c.samples,
                       "clamped_samples": c.clamped_samples, "stats": c.stats} for c in evaluation.cases],
            "table": {"y": evaluation.table["y"].values.tolist(),
                      "wheel_contact": evaluation.table["wheel_contact"].values.tolist(),
                      "rail_contact": evaluation.table["rail_contact"].values.tolist(),
                      "delta_r": evaluation.table["delta_r"].values.tolist()},
        }

    def _journal(self, entry: dict) -> None:
        self.entries.append(entry)
        if self.directory is not None:
            _atomic_write(self.directory / "journal" / f"step_{entry['index']:06d}.json", json.dumps(entry))

    def start_directory(self) -> None:
        """Create the run directory (journal/, run.json); refused if it holds a run already."""
        self._start_directory()

    def _start_directory(self) -> None:
        d = self.directory
        if (d / RUN_FILE).exists():
            raise FileExistsError(f"{d} already holds a run; continue it with --resume or choose another --out")
        (d / "journal").mkdir(parents=True, exist_ok=True)
        _atomic_write(d / RUN_FILE, json.dumps({"config": self.config.to_toml(),
                                                "base_directory": self.config.base_directory}))

    @staticmethod
    def load_entries(directory: Path) -> list[dict]:
        files = sorted((directory / "journal").glob("step_[0-9]*[0-9].json"))
        entries = []
        for i, path in enumerate(files):
            if path.name != f"step_{i:06d}.json":
                raise ProfileWearError(f"{directory / 'journal'}: step file {i} missing before {path.name}")
            try:
                entries.append(json.loads(path.read_text()))
            except (json.JSONDecodeError, UnicodeDecodeError) as exc:  # written atomically: damaged afterwards
                raise ProfileWearError(f"{path}: not a journal entry ({exc}); the file is damaged: move it away "
                                       f"to resume from the step before it") from None
        return entries

    # ------------------------------------------------------------------ the march
    def outer_scheme(self):
        """The outer scheme of ``[outer]``: Heun (embedded Euler error) or Euler from
        :mod:`railwear.integrate.outer`, under the max-depth controller (and the error
        controller when ``[outer] tolerance`` is set) of :mod:`railwear.integrate.step_control`,
        moving profile states (:class:`ProfileSpace`)."""
        from railwear.integrate.outer import ControlledScheme, EulerTrial, HeunTrial
        from railwear.integrate.step_control import CombinedController, ErrorController, MaxDepthController

        cfg = self.config.outer
        ctl = MaxDepthController(max_depth=cfg.max_depth, min_step_km=cfg.min_step_km, max_step_km=cfg.max_step_km)
        if cfg.tolerance is not None:
            ctl = CombinedController(ctl, ErrorController(cfg.tolerance, order=1, min_step_km=cfg.min_step_km,
                                                          max_step_km=cfg.max_step_km))
        smooth = None
        if cfg.depth_control == "applied":
            # judged on the grids of the state the step starts from (the update smooths on those)
            def smooth(depths):
                return smoothed_depths(self._state, depths)

            ctl = AppliedDepthControl(ctl, smooth)
        trial = HeunTrial() if cfg.scheme == "heun" else EulerTrial()
        self.space = ProfileSpace(heun=cfg.scheme == "heun", update=self.update, max_depth=cfg.max_depth,
                                  min_step_km=cfg.min_step_km, smooth=smooth)
        return ControlledScheme(trial, ctl, self.space, max_rejections=20)

    # ------------------------------------------------------------------ OuterDriver contract
    @property
    def final_time(self) -> float:
        return self.config.outer.final_mileage_km

    def rate(self, state: ProfilePairState):
        """The outer right-hand side as :func:`railwear.integrate.outer.march` calls it (a Heun
        predictor without the measures)."""
        evaluation = self.evaluate(state, accepted=state is not self.space.predicted)
        return evaluation.rates, evaluation

    def on_stopped(self, accepted) -> RunEnd:  # a case failed on the predicted profiles
        return RunEnd("failure", accepted.step.infos[-1].failure, self._state.mileage_km)

    def on_failed(self, accepted) -> RunEnd:  # a case failed on the accepted profiles
        return RunEnd("failure", accepted.info.failure, self._state.mileage_km)

    def on_accepted(self, accepted) -> RunEnd | None:
        outer, new, new_eval = accepted.step, accepted.values, accepted.info
        dl, law = outer.step, self._evaluation.law_rates
        if self.config.outer.scheme == "heun":
            pred = outer.infos[-1].law_rates
            areas = {k: 0.5 * dl * (law[k] + pred[k]) for k in new.names}
        else:
            areas = {k: dl * law[k] for k in new.names}
        index = len(self.entries)
        self._journal(self._entry(index, new, self._state, new_eval, areas, dl, accepted.next_step, outer.rejected,
                                  self.collections - self._collections_before))
        self._collections_before = self.collections
        self._state, self._evaluation = new, new_eval
        if self.progress:
            self.progress(index, new.mileage_km,
                          max(float(np.max(np.abs(new[k].worn_depth()))) for k in new.names) * 1e3)
        return self._ended(self.entries)

    def on_end(self) -> RunEnd:
        cfg = self.config.outer
        return self._ended(self.entries) or RunEnd("max_steps", f"stopped after {cfg.max_steps} outer steps",
                                                   self._state.mileage_km)

    def run(self, resume: bool = False) -> RunEnd:
        """March from the last journaled state (or the new profiles) on the shared loop
        (:meth:`OuterDriver.march_from`, i.e. :func:`railwear.integrate.outer.march`, the loop
        of the disk's driver), one journal entry per accepted step, until :meth:`_ended` says why
        the run ends."""
        from railwear.geometry.tables import TableError
        from railwear.geometry.wheelset import GeometryError
        from railwear.integrate.outer import OuterStepError
        from railwear.profiles.profile import ProfileError

        # what worn profiles can raise in an update or in their contact tables: the run ends as a
        # failure that says where, with the journal of the steps before (none: nothing is kept)
        state_errors = (ProfileError, GeometryError, TableError)
        started = time.perf_counter()
        cfg = self.config.outer
        self.scheme = self.outer_scheme()
        first_state = None if resume else self._initial_state()  # a bad profile file stops here, before anything is written
        if resume:
            if self.directory is None:
                raise ProfileWearError("resume needs a run directory")
            self.entries = self.load_entries(self.directory)
        elif self.directory is not None:
            self._start_directory()
        end = None
        if self.entries:
            last = self.entries[-1]
            state = state_from_dict(last["state"])
            evaluation = Evaluation({k: np.asarray(v) for k, v in last["rates"].items()}, last["law_rates"], [],
                                    xr.Dataset(), last["measures"])
            step = last["next_step_km"]
            self.collections = sum(e["collections"] for e in self.entries)
            self.evaluations = int(last.get("evaluations", self.collections // max(1, len(self.weights))))
            end = self._ended(self.entries)
        else:
            state = first_state if first_state is not None else self._initial_state()  # resumed before its first entry
            try:
                evaluation = self.evaluate(state)
            except state_errors as exc:
                evaluation = Evaluation({}, {}, [], xr.Dataset(), {},
                                        f"the contact tables of the initial profiles failed: {exc}")
            if evaluation.failure:
                end = RunEnd("failure", evaluation.failure, state.mileage_km)
            else:
                self._state = state  # the state the controller's depths are judged on
                step = cfg.first_step_km or self.scheme.controller.propose(evaluation.rates)
                zero = {k: 0.0 for k in state.names}
                self._journal(self._entry(0, state, state, evaluation, zero, 0.0, step, 0, self.collections))
                end = self._ended(self.entries)
        if end is None:
            self._state, self._evaluation, self._collections_before = state, evaluation, self.collections
            try:
                end = self.march_from(state, state.mileage_km, step, evaluation.rates,
                                      max_steps=cfg.max_steps - (len(self.entries) - 1))
            except OuterStepError as exc:
                end = RunEnd("failure", str(exc), self._state.mileage_km)
            except state_errors as exc:
                end = RunEnd("failure", f"the profile update or contact tables after {self._state.mileage_km:.6g} km "
                             f"failed: {exc}", self._state.mileage_km)
        end.steps = len(self.entries) - 1
        end.collections = self.collections
        end.wall_time_s = time.perf_counter() - started
        if self.directory is not None and self.entries:
            self.write_results()
        return end

    def _initial_state(self) -> ProfilePairState:
        """:func:`initial_state` of the config; a profile file that cannot be read or is not a
        plausible profile raises :class:`ProfileWearError` (its message names the file)."""
        from railwear.geometry.wear_geometry import contact_geometry
        from railwear.geometry.wheelset import GeometryError, check_wheelset_fits
        from railwear.profiles.profile import ProfileError

        try:
            state = initial_state(self.config)
            for i, pair in enumerate(getattr(state, "pairs", (state,)), start=1):
                where = "[profiles] gauge and flange_back" + (f" (wheelset {i})" if hasattr(state, "pairs") else "")
                check_wheelset_fits(contact_geometry(pair, geometry_options(self.config)), where)
                cases = self.config.simulation_set.cases
                for track in sorted({track_of(self.config, c) for c in cases} - {track_of(self.config, None)}):
                    name = next(c.name for c in cases if track_of(self.config, c) == track)
                    at = f"simulation_set.cases {name!r}: gauge {track[0]:g} m, inclination {track[1]:g}" + \
                        (f" (wheelset {i})" if hasattr(state, "pairs") else "")
                    check_wheelset_fits(contact_geometry(pair, geometry_options(with_track(self.config, track))), at)
            return state
        except (ProfileError, GeometryError) as exc:
            raise ProfileWearError(str(exc)) from None

    def _ended(self, entries: list[dict]) -> RunEnd | None:
        """None if the run goes on after the last entry; else why it ends."""
        cfg = self.config.outer
        last = entries[-1]
        mileage = float(last["state"]["attrs"]["mileage_km"])
        limit = first_limit(entries, cfg)
        if limit is not None:
            name, at, where = limit
            wheel = where.replace("_", " ").replace("wheelset", "wheelset ") if where else ""
            return RunEnd("limit", f"reprofiling limit {name} reached at {at:.6g} km" + (f" ({wheel} wheel)" if
                          where in ("left", "right") else f" ({wheel})" if wheel else ""), mileage, name, at,
                          extra={"limit_wheel": where or None})
        if mileage >= cfg.final_mileage_km * (1 - 1e-12):
            return RunEnd("final_mileage", f"reached the final mileage {cfg.final_mileage_km:g} km", mileage)
        if len(entries) - 1 >= cfg.max_steps:
            return RunEnd("max_steps", f"stopped after {cfg.max_steps} outer steps", mileage)
        return None

    # ------------------------------------------------------------------ results
    def dataset(self) -> xr.Dataset:
        return build_dataset(self.entries, self.config)

    def write_results(self) -> None:
        ds = self.dataset()
        tmp = self.directory / (RESULTS_FILE + ".tmp")
        ds.to_netcdf(tmp, engine="scipy", format="NETCDF3_64BIT")
        os.replace(tmp, self.directory / RESULTS_FILE)


def _extreme(value, sense: int) -> tuple[float, str]:
    """(the largest (sense > 0) or smallest measure, which wheel: "left", "wheelset2_right",
    "wheelset1" or "" for a scalar) of a state's measure."""
    if isinstance(value, dict):
        finite = {k: v for k, v in value.items() if v is not None and math.isfinite(v)}
        if not finite:
            return math.nan, ""
        where = (max if sense > 0 else min)(finite, key=finite.get)
        return float(finite[where]), where
    return (math.nan if value is None else float(value)), ""


def first_limit(entries: list[dict], outer) -> tuple[str, float, str] | None:
    """The first reprofiling limit crossed (name, mileage [km] interpolated linearly between the
    two entries around the crossing, and which wheel: a side, or on a vehicle
    ``wheelset{i}_{side}`` / ``wheelset{i}`` for the conicity), or None. Sd, Sh, qR count on
    any wheel."""
    for i in range(len(entries)):
        m = entries[i]["measures"]
        for name, (key, measure, sense) in LIMIT_KEYS.items():
            lim = getattr(outer, key)
            if lim is None:
                continue
            val, where = _extreme(m[measure], sense)
            if not math.isfinite(val) or sense * (val - lim) < 0:
                continue
            at = float(entries[i]["state"]["attrs"]["mileage_km"])
            if i > 0:
                pv = entries[i - 1]["measures"][measure]
                pv = pv.get(where, math.nan) if isinstance(pv, dict) else pv
                pv = math.nan if pv is None else float(pv)
                p_at = float(entries[i - 1]["state"]["attrs"]["mileage_km"])
                if math.isfinite(pv) and val != pv:
                    at = p_at + (lim - pv) / (val - pv) * (at - p_at)
            return name, at, where
    return None


def build_dataset(entries: list[dict], config) -> xr.Dataset:
    """results.nc from the journal entries (module docstring of the results in docs/profile-wear.md)."""
    records = [xr.Dataset.from_dict(e["record"]) for e in entries]
    ds = xr.concat(records, dim="step", coords="minimal", compat="override", data_vars="all")
    for name in ("wheel_y_mm", "rail_y_mm"):
        if "step" in ds[name].dims:
            ds = ds.assign_coords({name: ds[name].isel(step=0, drop=True)})
    n = len(entries)
    ds = ds.assign_coords(step=np.arange(n))
    ds["step_km"] = ("step", [e["step_km"] for e in entries], {"units": "km", "description": "outer step that led to this row"})
    ds["collections"] = ("step", [e["collections"] for e in entries], {"units": "1"})
    ds["rejected_steps"] = ("step", [e["rejected"] for e in entries], {"units": "1"})
    ds["retabulation_s"] = ("step", [e["measures"].get("retabulation_s", math.nan) for e in entries], {"units": "s"})
    vehicle = entries[0]["state"].get("kind") == "vehicle"
    n_ws = len(entries[0]["state"]["pairs"]) if vehicle else 0
    sides = ("left", "right")
    # current profiles (own frames) per step; a vehicle's wheels per wheelset, the rails once
    for body in ("wheel", "rail"):
        nn = ds.sizes[f"{body}_node"]
        per = vehicle and body == "wheel"
        for coord in ("y", "z"):
            arr = np.full((n, n_ws, 2, nn) if per else (n, 2, nn), np.nan)
            for i, e in enumerate(entries):
                pairs = e["state"]["pairs"] if vehicle else [e["state"]]
                for w, pair in enumerate(pairs if per else pairs[:1]):
                    for j, side in enumerate(sides):
                        v = np.asarray(pair["data"][f"{body}_{side}_{coord}"]) * 1e3
                        if per:
                            arr[i, w, j, : v.size] = v
                        else:
                            arr[i, j, : v.size] = v
            dims = ("step", "wheelset", "side", f"{body}_node") if per else ("step", "side", f"{body}_node")
            ds[f"{body}_profile_{coord}_mm"] = (dims, arr, {"units": "mm", "description": f"current {body} profile, own frame"})
    # per-case wear distributions at each state
    names = [c.name for c in config.simulation_set.cases]
    ds = ds.assign_coords(case=("case", names))
    ds["case_weight"] = ("case", config.simulation_set.weights, {"units": "1", "description": "share of the mileage"})
    passages = config.wear.rail_passages_per_km
    for body in ("wheel", "rail"):
        nn = ds.sizes[f"{body}_node"]
        per = vehicle and body == "wheel"
        arr = np.full((n, len(names), n_ws, 2, nn) if per else (n, len(names), 2, nn), np.nan)
        for i, e in enumerate(entries):
            for c, case in enumerate(e["cases"]):
                for j, side in enumerate(sides):
                    factor = 1e6 * (1.0 if body == "wheel" else passages)  # m/km -> mm per 1000 km
                    if per:
                        for w in range(n_ws):
                            v = np.asarray(case["depth"][f"wheelset{w + 1}_{body}_{side}"]) * factor
                            arr[i, c, w, j, : v.size] = v
                    else:
                        v = np.asarray(case["depth"][f"{body}_{side}"]) * factor
                        arr[i, c, j, : v.size] = v
        dims = ("step", "case", "wheelset", "side", f"{body}_node") if per else ("step", "case", "side", f"{body}_node")
        ds[f"case_{body}_wear_rate"] = (dims, arr, {
            "units": "mm / 1000 km", "description": f"{body} wear rate of each case at this state (unweighted)"})
    ds["case_converged"] = (("step", "case"), [[int(c["converged"]) for c in e["cases"]] for e in entries], {"units": "1"})
    ds["case_window"] = (("step", "case"), [[c["window_s"] for c in e["cases"]] for e in entries], {"units": "s"})
    if config.model.name == "vehicle":
        n_vehicle = config.n_wheelsets
        ds["case_flange_contact_share"] = (("step", "case", "wheelset", "side"), [[[[
            c["stats"].get(f"wheelset{w + 1}_flange_contact_share_{s}", math.nan) for s in sides]
            for w in range(n_vehicle)] for c in e["cases"]] for e in entries], {
            "units": "1", "description": "share of the window with a contact steeper than 0.8 rad, per wheelset"})
        ds = ds.assign_coords(wheelset=("wheelset", np.arange(1, n_vehicle + 1), {"description": "1 = leading"}))
    else:
        ds["case_flange_contact_share"] = (("step", "case", "side"), [[[c["stats"].get(f"flange_contact_share_{s}", math.nan)
                                                                        for s in sides] for c in e["cases"]]
                                                                      for e in entries], {"units": "1"})
    # the contact tables (paper's Fig. 7); a vehicle's per wheelset
    y = np.asarray(entries[0]["table"]["y"])
    ds = ds.assign_coords(shift_mm=("shift", y * 1e3, {"units": "mm", "description": "lateral shift of the wheelset"}))
    lead = ("step", "wheelset") if vehicle else ("step",)
    for key in ("wheel_contact", "rail_contact"):
        ds[f"table_{key}_mm"] = (lead + ("shift", "side"), 1e3 * np.array([e["table"][key] for e in entries]),
                                 {"units": "mm", "description": f"{key.replace('_', ' ')} position, own frame"})
    ds["table_delta_r_mm"] = (lead + ("shift",), 1e3 * np.array([e["table"]["delta_r"] for e in entries]),
                              {"units": "mm", "description": "rolling radius difference right - left"})
    ds = ds.set_coords("mileage_km")
    ds.attrs = {"title": "railwear profile wear", "config": config.to_toml(), "slow_time": "mileage_km",
                "model": config.model.name, "n_wheelsets": int(getattr(config, "n_wheelsets", 1)),
                "wheel_profiles": ("per-wheelset" if vehicle else "shared" if config.model.name == "vehicle"
                                   else "one wheelset"), **law_sources(config)}
    from railwear.profile_wear.results import declare

    return declare(ds, per_wheelset=vehicle, vehicle=config.model.name == "vehicle")


def law_sources(config) -> dict:
    """attrs naming the wear and creep laws of the run and their published sources."""
    from railwear.contact.creep_laws import creep_law_source
    from railwear.wear.laws import WEAR_LAWS

    law = WEAR_LAWS[config.wear.law]
    return {"wear_law": config.wear.law, "wear_law_source": law.source, "wear_scale": float(config.wear.scale),
            "creep_law": config.creep.law, "creep_law_source": creep_law_source(config.creep.law)}


def summary_of(end: RunEnd, entries: list[dict]) -> dict:
    """summary.json: why and where the run ended, the first limit, the final measures."""
    last = entries[-1]
    m = last["measures"]
    state = state_from_dict(last["state"])
    worn = {k: float(np.nanmax(np.abs(state[k].worn_depth()))) * 1e3 for k in state.names}
    return _json_safe({
        "status": end.status, "message": end.message,
        "final_mileage_km": float(last["state"]["attrs"]["mileage_km"]),
        "mileage_to_limit_km": end.mileage_to_limit_km, "limit": end.limit,
        "limit_wheel": end.extra.get("limit_wheel"),
        "outer_steps": len(entries) - 1, "collections": int(sum(e["collections"] for e in entries)),
        "all_collections_converged": bool(all(c["converged"] for e in entries for c in e["cases"])),
        "flange_thickness_mm": m["flange_thickness_mm"], "flange_height_mm": m["flange_height_mm"],
        "qr_mm": m["qr_mm"], "equivalent_conicity": m["equivalent_conicity"],
        "initial_equivalent_conicity": entries[0]["measures"]["equivalent_conicity"],
        "max_worn_depth_mm": worn, "wall_time_s": end.wall_time_s,
    })


def _json_safe(value):
    """NaN and inf become None (null in summary.json, which stays strict JSON)."""
    if isinstance(value, dict):
        return {k: _json_safe(v) for k, v in value.items()}
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value
