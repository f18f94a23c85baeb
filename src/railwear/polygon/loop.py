"""The time-domain two-scale loop on out-of-round wheels (``railwear polygon CONFIG --out DIR``).

Fast scale (:mod:`railwear.polygon.kernel`): each wheel of the wheelset rolls over its own rail
of the periodic track for ``revolutions`` whole revolutions (after ``warmup`` at the start),
its radius a periodic cubic B-spline on ``nodes`` nodes read at the contact's wheel angle, the
Hertz contact nonlinear; the load factor (N/N_0)^kappa is binned per wheel angle.
Slow scale: the running distance s [km]; per outer step of ``step_km`` (explicit Euler) every
wheel's nodal radii lose w_bar / 1000 km x step x (their angle's mean load factor): the wear
law of the spectrum (docs/polygon.md), now with the contact's true force history. The fast
state carries over from one collection to the next (the wheel keeps rolling along the track).

The wheels: a rigid axle whose roll inertia is that of its two wheels as point masses at the
rails moves each wheel on its own primary suspension independently, so the loop runs one
wheel-on-rail system per wheel (each with its own radius function and initial deviation).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from railwear.analysis.orders import harmonic_amplitudes
from railwear.polygon import kernel as _kernel
from railwear.polygon.config import PolygonConfig
from railwear.polygon.model import WheelTrackModel
from railwear.surfaces.periodic import PeriodicSplineSurface, node_angles
from railwear.surfaces.shapes import trough_radius

MAX_ORDER_REPORTED = 40
RK4_TIME_STEP = 2.0e-5  # s: the full track's RK4 step when loop.time_step is None


def initial_deviation(config: PolygonConfig, wheel: int) -> np.ndarray:
    """The initial radius deviation at the nodes [m] of wheel ``wheel`` (0-based); ValueError (one line)
    for a shape the node grid does not resolve."""
    loop = config.loop
    nodes = loop.nodes
    tau = node_angles(nodes)
    spacing = 2 * math.pi / nodes
    if loop.initial == "round" or (loop.initial_wheels == "first" and wheel > 0):
        return np.zeros(nodes)
    if loop.initial == "trough":
        if loop.trough_half_width < 2 * spacing:
            raise ValueError(f"loop.trough_half_width = {loop.trough_half_width:g} rad is not resolved on loop.nodes = "
                             f"{nodes} (need at least 2 node spacings, {2 * spacing:.4g} rad)")
        return trough_radius(tau, 0.0, loop.trough_depth, loop.trough_half_width, loop.trough_centre)
    if loop.initial == "flat":
        return flat_deviation(tau, config.vehicle.wheel_radius, loop.flat_length, loop.flat_depth, loop.flat_centre,
                              nodes)
    if loop.initial_amplitude == 0.0:
        return np.zeros(nodes)
    if loop.initial == "eccentric":
        return loop.initial_amplitude * np.cos(tau)
    if loop.initial == "harmonic":
        if not 2 * loop.initial_order < nodes:
            raise ValueError(f"loop.initial_order = {loop.initial_order} is not resolved on loop.nodes = "
                             f"{nodes} (need 2 n < nodes)")
        return loop.initial_amplitude * np.cos(loop.initial_order * tau)
    rng = np.random.default_rng(loop.seed + wheel)
    top = min(MAX_ORDER_REPORTED, (nodes - 1) // 2)
    phases = rng.uniform(0.0, 2 * math.pi, top)
    return loop.initial_amplitude * sum(np.cos(n * tau + phases[n - 1]) for n in range(1, top + 1))


def flat_deviation(tau, radius: float, length: float, depth: float, centre: float, nodes: int) -> np.ndarray:
    """A rounded (worn) wheel flat: -(d / 2) (1 + cos(2 pi s / l)) for |s| < l / 2, s = R (tau - centre)
    the arc length from its centre [m] (the haversine flat of the out-of-round literature, e.g. Nielsen
    and Johansson, Proc. IMechE F 214 (2000) 79-91); ValueError if fewer than 4 nodes fall on it."""
    half_angle = 0.5 * length / radius
    if half_angle < 2 * (2 * math.pi / nodes):
        raise ValueError(f"loop.flat_length = {length:g} m is not resolved on loop.nodes = {nodes} (a flat needs at "
                         f"least 4 node spacings, {4 * 2 * math.pi / nodes * radius:.4g} m on R = {radius:g} m)")
    offset = (np.asarray(tau, dtype=float) - centre + math.pi) % (2 * math.pi) - math.pi
    s = radius * offset
    return np.where(np.abs(s) < 0.5 * length, -0.5 * depth * (1 + np.cos(2 * math.pi * s / length)), 0.0)


@dataclass
class WheelState:
    """One wheel's fast state (track and wheel) and its fast time [s]."""

    y: np.ndarray
    t: float = 0.0
    x0: float = 0.0


@dataclass
class Collection:
    load_factor: np.ndarray   # mean (N/N_0)^kappa per node [-]
    min_force: float          # [N]
    max_force: float          # [N]
    friction_use: float = 0.0  # largest |F_x| / N of the collection (the wheels' spin only) [-]


def static_track(model: WheelTrackModel) -> tuple[list, float]:
    """The track's static displacement under the static wheel load N_0 at each bay position of
    ``model`` and the contact's reference approach [m]: the Hertz approach, the residual
    compliance's share and the static rail deflection averaged over the bay."""
    track = model.track
    _, _, k = track.matrices()
    statics, deflections = [], []
    for x in model.positions:
        b = track.input_vector(float(x))
        u = np.linalg.solve(k, b * model.static_load)
        statics.append(u)
        deflections.append(float(b @ u))
    delta_ref = model.hertz.approach + track.residual_compliance * model.static_load + float(np.mean(deflections))
    return statics, delta_ref


class _OnTrack:
    """What both time-domain models hold: the config, the linearised model, the nominal radius
    R_0 [m], the static load N_0 [N], the Hertz constant C_H = N_0 / delta_0^(3/2) [N/m^1.5], and
    the static track under N_0 with the contact's reference approach (:func:`static_track`)."""

    def __init__(self, config: PolygonConfig, model: WheelTrackModel | None = None):
        self.config = config
        self.model = WheelTrackModel(config) if model is None else model
        m = self.model
        self.r0 = m.wheel_radius
        self.n0 = m.static_load
        self.c_hertz = m.static_load / m.hertz.approach ** 1.5
        self._statics, self.delta_ref = static_track(m)


class WheelOnTrack(_OnTrack):
    """The time-domain model of one wheel on its rail (arrays for :func:`kernel.collect`)."""

    def __init__(self, config: PolygonConfig, model: WheelTrackModel | None = None):
        super().__init__(config, model)
        track = self.model.track
        self.residual = track.residual_compliance
        self.arrays = track.kernel_arrays()

    def start(self) -> WheelState:
        """Static track under N_0 at the first bay position, the wheel at rest there."""
        track = self.model.track
        u = self._statics[0]
        y = np.zeros(track.state_size + 2)
        y[:u.size] = u
        return WheelState(y=y, t=0.0, x0=float(self.model.positions[0]))

    def collect(self, state: WheelState, deviation: np.ndarray, warmup: float) -> Collection:
        """Advance ``state`` by ``warmup`` [s] and ``revolutions`` whole revolutions on the radius
        R_0 + ``deviation`` less its mean; the mean load factor per node."""
        loop = self.config.loop
        speed = loop.speed
        # the uniform part of the wear (the mean radius loss, 25 um per 500 km) is left out of the contact:
        # it changes the dynamics by nothing but a transient at each step's start, which would be binned
        deviation = np.asarray(deviation, dtype=float)
        coefficients = PeriodicSplineSurface(self.r0 + deviation - deviation.mean()).coefficients
        period = 2 * math.pi * self.r0 / speed
        n_steps = max(1, int(math.ceil(loop.revolutions * period / (loop.time_step or RK4_TIME_STEP))))
        dt = loop.revolutions * period / n_steps
        n_warm = int(round(warmup / dt))
        bins = np.zeros(loop.nodes)
        extremes = np.zeros(2)
        m = self.model
        state.t = _kernel.collect(state.y, state.t, dt, n_warm, n_steps, coefficients, self.r0, state.x0, 0.0, speed,
                                  *self.arrays, m.unsprung_mass, m.primary_stiffness, m.primary_damping, self.n0,
                                  self.c_hertz, self.delta_ref, self.residual, m.config.wear.load_exponent, bins,
                                  extremes)
        distance_per_bin = loop.revolutions * 2 * math.pi * self.r0 / loop.nodes
        return Collection(bins / distance_per_bin, float(extremes[0]), float(extremes[1]))


@dataclass
class AxleState:
    """Every wheel's fast state on the track's kept modes (:class:`AxleOnTrack`) and the fast time [s]."""

    eta: np.ndarray      # (wheels, kept) modal state [complex]
    g: np.ndarray        # (wheels, kept) the last step's modal input b_k(x) N [complex]
    wheel: np.ndarray    # (wheels, 3): z [m], z' [m/s], N [N]
    spin: np.ndarray     # (2, wheels): theta [rad], omega [rad/s], the spin less V t / R_0
    t: float = 0.0
    x0: float = 0.0


class AxleOnTrack(_OnTrack):
    """The time-domain model of the axle's wheels on their rails, the track reduced to its complex
    modes below ``loop.track_cutoff`` (:mod:`railwear.polygon.modal`, kernel
    :func:`kernel.collect_modal`)."""

    def __init__(self, config: PolygonConfig, model: WheelTrackModel | None = None):
        from railwear.polygon.modal import reduce_track

        super().__init__(config, model)
        m = self.model
        track = m.track
        self.modal = reduce_track(track, config.loop.track_cutoff)
        n = self._statics[0].size
        y = np.zeros(2 * n)
        y[:n] = self._statics[0]
        self._eta0 = self.modal.to_modal @ y
        x0 = float(m.positions[0])
        phi = track.mode_shapes(x0)
        self._g0 = (self.modal.to_modal[:, n:n + track.n_modes] @ phi) * self.n0
        self._x0 = x0

    def time_step(self) -> float:
        """The fast step [s]: ``loop.time_step`` or, when None, a tenth of the period of the
        highest frequency the force history carries (the loop's orders up to 40 or the P2 band):
        see docs/polygon.md."""
        loop = self.config.loop
        if loop.time_step is not None:
            return loop.time_step
        return auto_time_step(self.config)

    def start(self, wheels: int | None = None) -> AxleState:
        """Every wheel (``loop.wheels`` unless given) on the static track under N_0 at the first bay
        position, at rest."""
        wheels = self.config.loop.wheels if wheels is None else wheels
        wheel = np.zeros((wheels, 3))
        wheel[:, 2] = self.n0
        return AxleState(eta=np.tile(self._eta0, (wheels, 1)), g=np.tile(self._g0, (wheels, 1)), wheel=wheel,
                         spin=np.zeros((2, wheels)), t=0.0, x0=self._x0)

    # --- the wheels' spin ------------------------------------------------------------------
    def creep_coefficient(self) -> float:
        """f11 = G a b C11 at the static load (Kalker's linear theory, C11 from
        :func:`railwear.contact.kalker.kalker_coefficients_kernel`) [N]."""
        from railwear.contact.kalker import kalker_coefficients_kernel

        v = self.config.vehicle
        h = self.model.hertz
        c11, _, _ = kalker_coefficients_kernel(h.a / h.b, v.poisson)
        return v.youngs_modulus / (2 * (1 + v.poisson)) * h.a * h.b * c11

    def spin_parameters(self, wheels: int, dt: float) -> tuple:
        """(rotation, xi0, f11, rigid, kt, ct, inertia, n_sub) of :func:`kernel.collect_modal`."""
        axle = self.config.axle
        rotation = axle.coupling != "none"
        f11 = self.creep_coefficient()
        j = axle.wheel_polar_inertia
        rigid = axle.coupling == "rigid"
        kt = axle.torsional_stiffness if axle.coupling == "torsion" else 0.0
        ct = 2 * axle.torsional_damping_ratio * math.sqrt(kt * j / 2) if kt > 0 else 0.0
        inertia = np.full(wheels, j)
        if rigid:
            inertia[0] = wheels * j
        # the fastest spin rates: the creep force's damping R_0^2 f11 / (V J) and the torsion mode
        fastest = self.r0 ** 2 * f11 / (self.config.loop.speed * j) + (math.sqrt(2 * kt / j) if kt > 0 else 0.0)
        n_sub = max(1, int(math.ceil(dt * fastest / SPIN_STEP))) if rotation else 1
        return rotation, axle.longitudinal_creep, f11, rigid, kt, ct, inertia, n_sub

    def advance(self, state: AxleState, coefficients: np.ndarray, dt: float, n_warm: int, n_steps: int):
        """Run the kernel from ``state`` (updated) for ``n_warm + n_steps`` steps of ``dt`` [s], the radius
        B-spline ``coefficients`` (wheels, nodes); returns (bins, extremes) of the last ``n_steps``."""
        from railwear.polygon.modal import mode_step, wheel_step

        md = self.modal
        m = self.model
        wheels = state.eta.shape[0]
        e, pq, q = mode_step(md.lam, dt)
        ad, g0w, g1w = wheel_step(m.unsprung_mass, m.primary_stiffness, m.primary_damping, dt)
        bins = np.zeros((wheels, self.config.loop.nodes))
        extremes = np.zeros((wheels, 3))
        law = _kernel.LAW_FRICTIONAL_POWER if self.config.wear.law == "frictional_power" else _kernel.LAW_LOAD
        state.t = _kernel.collect_modal(
            state.eta, state.g, state.wheel, state.spin, state.t, dt, n_warm, n_steps, coefficients, self.r0,
            state.x0, self.config.loop.speed, e, pq, q, md.c_val, md.c_der, md.b_val, md.b_der, md.rho, md.spacing,
            md.length, ad, g0w, g1w, self.n0, self.c_hertz, self.delta_ref, law, m.config.wear.load_exponent,
            *self.spin_parameters(wheels, dt), bins, extremes, np.empty(md.n_kept, dtype=complex),
            np.empty(md.n_kept, dtype=complex), np.empty((wheels, md.n_kept), dtype=complex))
        return bins, extremes

    def collect(self, state: AxleState, deviations: np.ndarray, warmup: float) -> list[Collection]:
        """Advance ``state`` by ``warmup`` [s] and ``revolutions`` whole revolutions, wheel w on the radius
        R_0 + ``deviations[w]`` less its mean; the mean load factor per node of each wheel."""
        loop = self.config.loop
        speed = loop.speed
        deviations = np.atleast_2d(np.asarray(deviations, dtype=float))
        if deviations.shape != (state.eta.shape[0], loop.nodes):
            raise ValueError(f"deviations of shape {deviations.shape}: one row of loop.nodes values per wheel of the state")
        coefficients = np.ascontiguousarray(np.stack([
            PeriodicSplineSurface(self.r0 + d - d.mean()).coefficients for d in deviations]))
        period = 2 * math.pi * self.r0 / speed
        n_steps = max(1, int(math.ceil(loop.revolutions * period / self.time_step())))
        dt = loop.revolutions * period / n_steps
        n_warm = int(round(warmup / dt))
        bins, extremes = self.advance(state, coefficients, dt, n_warm, n_steps)
        wheels = deviations.shape[0]
        distance_per_bin = loop.revolutions * 2 * math.pi * self.r0 / loop.nodes
        return [Collection(bins[w] / distance_per_bin, float(extremes[w, 0]), float(extremes[w, 1]),
                           float(extremes[w, 2])) for w in range(wheels)]


def auto_time_step(config: PolygonConfig) -> float:
    """The modal integrator's step when ``loop.time_step`` is None [s]: a tenth of the period of the
    highest reported order's passing frequency (order 40 times the rotation frequency), at most
    ``MAX_AUTO_STEP``. The track's modes are stepped exactly and the contact implicitly, so the step
    resolves the force history, not the stiffest mode (docs/polygon.md has the convergence)."""
    rotation = config.loop.speed / (2 * math.pi * config.vehicle.wheel_radius)
    return min(MAX_AUTO_STEP, 1.0 / (STEPS_PER_PERIOD * MAX_ORDER_REPORTED * rotation))


STEPS_PER_PERIOD = 10
SPIN_STEP = 0.5  # largest (fastest spin rate) x (RK4 sub-step) [-]
MAX_AUTO_STEP = 2.0e-4  # s


@dataclass
class LoopRun:
    config: PolygonConfig
    mileage_km: list[float] = field(default_factory=list)
    deviation: list[np.ndarray] = field(default_factory=list)     # per step: (wheels, nodes) [m]
    min_force: list[np.ndarray] = field(default_factory=list)     # per step: (wheels,) [N]
    max_force: list[np.ndarray] = field(default_factory=list)
    lift_off: bool = False
    saturated: bool = False   # |F_x| > mu N somewhere: the linear creep law does not hold
    friction_use: float = 0.0  # largest |F_x| / N over the run [-]
    wall_time: float = 0.0

    def orders(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Harmonic amplitudes (steps, wheels, orders 1..40) [m], and the dominant order and its
        amplitude per step and wheel."""
        dev = np.array(self.deviation)
        amplitudes, _ = harmonic_amplitudes(dev)
        top = min(MAX_ORDER_REPORTED, amplitudes.shape[-1] - 1)
        amplitudes = amplitudes[..., 1:top + 1]
        dominant = 1 + np.argmax(amplitudes, axis=-1)
        return amplitudes, dominant, np.take_along_axis(amplitudes, dominant[..., None] - 1, axis=-1)[..., 0]


class Journal:
    """The loop's per-step journal in ``DIR/journal``: one ``step_NNNNNN.npz`` per outer step (its
    mileage, the radii before the step's wear, the load factors, the force extremes and the fast
    state after its collection), each written to a temporary file, flushed and renamed into place:
    a run killed at any instant leaves whole steps only, and ``--resume`` continues from the last
    one bit for bit (the same arithmetic in the same order)."""

    def __init__(self, directory):
        from pathlib import Path

        self.directory = Path(directory) / "journal"

    def write(self, step: int, arrays: dict) -> None:
        import os

        self.directory.mkdir(parents=True, exist_ok=True)
        final = self.directory / f"step_{step:06d}.npz"
        tmp = self.directory / f".step_{step:06d}.npz.tmp"
        with open(tmp, "wb") as handle:
            np.savez(handle, **arrays)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, final)

    def read(self) -> list[dict]:
        """The whole steps written, in order from step 0 (a gap ends the list; temporary files of an
        interrupted write are removed)."""
        if not self.directory.is_dir():
            return []
        for leftover in self.directory.glob(".step_*.npz.tmp"):
            leftover.unlink(missing_ok=True)
        records = []
        while True:
            path = self.directory / f"step_{len(records):06d}.npz"
            if not path.is_file():
                return records
            with np.load(path) as data:
                records.append({name: data[name].copy() for name in data.files})


def _state_arrays(states) -> dict:
    if isinstance(states, AxleState):
        return {"eta": states.eta, "g": states.g, "wheel": states.wheel, "spin": states.spin,
                "t": np.array([states.t]), "x0": np.array([states.x0])}
    return {"y": np.stack([s.y for s in states]), "t": np.array([s.t for s in states]),
            "x0": np.array([s.x0 for s in states])}


def _restore_state(states, record: dict) -> None:
    if isinstance(states, AxleState):
        states.eta[...] = record["eta"]
        states.g[...] = record["g"]
        states.wheel[...] = record["wheel"]
        states.spin[...] = record["spin"]
        states.t = float(record["t"][0])
        states.x0 = float(record["x0"][0])
        return
    for w, s in enumerate(states):
        s.y[...] = record["y"][w]
        s.t = float(record["t"][w])
        s.x0 = float(record["x0"][w])


def run_loop(config: PolygonConfig, progress=None, journal: Journal | None = None) -> LoopRun:
    """The two-scale loop from mileage 0 to ``loop.final_mileage_km``; stops early on lift-off. With a
    ``journal``, every outer step is journalled, and the steps already there are taken as run: the loop
    continues after the last (``--resume``), or only rebuilds the run when it had ended."""
    started = time.perf_counter()
    loop = config.loop
    rate = config.wear.radial_wear_rate / 1000.0  # m per km at N_0
    deviations = np.array([initial_deviation(config, w) for w in range(loop.wheels)])
    if loop.integrator == "rk4":
        wheel = WheelOnTrack(config)
        states = [wheel.start() for _ in range(loop.wheels)]

        def collect(warmup):
            return [wheel.collect(states[w], deviations[w], warmup) for w in range(loop.wheels)]
    else:
        axle = AxleOnTrack(config)
        states = axle.start()

        def collect(warmup):
            return axle.collect(states, deviations, warmup)
    run = LoopRun(config)
    mileage = 0.0
    steps = int(math.ceil(loop.final_mileage_km / loop.step_km - 1e-9))
    first_step = 0
    records = journal.read() if journal is not None else []
    for record in records:
        run.mileage_km.append(float(record["mileage_km"][0]))
        run.deviation.append(record["deviation"].copy())
        run.min_force.append(record["min_force"].copy())
        run.max_force.append(record["max_force"].copy())
        use = float(record["friction_use"][0])
        run.friction_use = max(run.friction_use, use)
        run.saturated = run.saturated or use > config.axle.friction_coefficient
    if records:
        last = records[-1]
        first_step = len(records)
        run.lift_off = bool(last["lift_off"][0])
        mileage = float(last["mileage_km"][0])
        if run.lift_off or first_step - 1 >= steps:
            first_step = steps + 1  # the run had ended: nothing to continue
        else:
            _restore_state(states, last)
            ds = min(loop.step_km, loop.final_mileage_km - mileage)
            deviations[...] = last["deviation"]
            for w in range(loop.wheels):
                deviations[w] = deviations[w] - ds * rate * last["load_factor"][w]
            mileage += ds
    for step in range(first_step, steps + 1):
        collections = collect(loop.warmup if step == 0 else 0.0)
        run.mileage_km.append(mileage)
        run.deviation.append(deviations.copy())
        run.min_force.append(np.array([c.min_force for c in collections]))
        run.max_force.append(np.array([c.max_force for c in collections]))
        lift_off = min(c.min_force for c in collections) <= 0.0
        use = max(c.friction_use for c in collections)
        run.friction_use = max(run.friction_use, use)
        if use > config.axle.friction_coefficient:
            run.saturated = True
        if journal is not None:
            journal.write(step, {"mileage_km": np.array([mileage]), "deviation": deviations,
                                 "load_factor": np.array([c.load_factor for c in collections]),
                                 "min_force": run.min_force[-1], "max_force": run.max_force[-1],
                                 "lift_off": np.array([lift_off]), "friction_use": np.array([use]),
                                 **_state_arrays(states)})
        if progress is not None:
            progress(step, mileage)
        if lift_off:
            run.lift_off = True
            break
        if step == steps:
            break
        ds = min(loop.step_km, loop.final_mileage_km - mileage)
        for w, c in enumerate(collections):
            deviations[w] = deviations[w] - ds * rate * c.load_factor
        mileage += ds
    run.wall_time = time.perf_counter() - started
    return run


UNITS = {"mileage_km": "km", "angle": "rad", "radius_change": "m", "radius_deviation": "m", "order_amplitude": "m",
         "dominant_order": "1", "dominant_amplitude": "m", "min_contact_force": "N", "max_contact_force": "N"}


def to_dataset(run: LoopRun):
    """results.nc's Dataset: radius change per wheel and step on ``mileage_km``, the orders."""
    import xarray as xr

    loop = run.config.loop
    dev = np.array(run.deviation)                       # (steps, wheels, nodes)
    amplitudes, dominant, dominant_amplitude = run.orders()
    coords = {"mileage_km": np.array(run.mileage_km), "wheel": np.arange(loop.wheels),
              "angle": node_angles(loop.nodes), "order": np.arange(1, amplitudes.shape[-1] + 1)}
    variables = {
        "radius_change": (("mileage_km", "wheel", "angle"), dev - dev[0][None], "radius change since mileage 0"),
        "radius_deviation": (("mileage_km", "wheel", "angle"), dev, "radius r(tau) - R_0 (the mean wear included)"),
        "order_amplitude": (("mileage_km", "wheel", "order"), amplitudes, "harmonic amplitude A_n of the radius"),
        "dominant_order": (("mileage_km", "wheel"), dominant.astype(np.int64), "order of the largest A_n, 1-40"),
        "dominant_amplitude": (("mileage_km", "wheel"), dominant_amplitude, "A_n of the dominant order"),
        "min_contact_force": (("mileage_km", "wheel"), np.array(run.min_force), "smallest contact force of the step's collection"),
        "max_contact_force": (("mileage_km", "wheel"), np.array(run.max_force), "largest contact force of the step's collection"),
    }
    ds = xr.Dataset({name: xr.DataArray(values, dims=dims, attrs={"units": UNITS[name], "long_name": text})
                     for name, (dims, values, text) in variables.items()}, coords=coords)
    for name in ("mileage_km", "angle"):
        ds[name].attrs["units"] = UNITS[name]
    ds["order"].attrs["units"] = "1"
    ds.attrs.update({"title": "railwear polygon", "speed_m_s": loop.speed, "wheel_radius_m": run.config.vehicle.wheel_radius,
                     "lift_off": int(run.lift_off), "config": run.config.to_toml()})
    return ds


def summary_of(run: LoopRun, config_file: str = "") -> dict:
    """summary.json: per wheel the dominant order and amplitude at the end, the initial order's
    growth rate fitted over the run [1/(1000 km)], the validity, the config as run."""
    loop = run.config.loop
    amplitudes, dominant, dominant_amplitude = run.orders()
    span = run.mileage_km[-1] - run.mileage_km[0]
    wheels = []
    for w in range(loop.wheels):
        entry = {"wheel": w, "final_dominant_order": int(dominant[-1, w]),
                 "final_dominant_amplitude_m": float(dominant_amplitude[-1, w])}
        n = 1 if loop.initial == "eccentric" else loop.initial_order
        if loop.initial in ("harmonic", "eccentric") and span > 0 and n <= amplitudes.shape[-1] and amplitudes[0, w, n - 1] > 0:
            entry["initial_order"] = n
            entry["initial_order_growth_rate_per_1000km"] = float(
                math.log(amplitudes[-1, w, n - 1] / amplitudes[0, w, n - 1]) / (span / 1000.0))
        wheels.append(entry)
    problems = ["lift-off: the contact force reached 0 (the linear wear law and the binning do not hold)"] \
        if run.lift_off else []
    if run.saturated:
        problems.append(f"the longitudinal creep force reached {run.friction_use:.3g} times the normal force, above "
                        f"axle.friction_coefficient "
                        f"= {run.config.axle.friction_coefficient:g}: the linear creep law does not hold")
    return {"command": "polygon", "name": run.config.name, "config_file": config_file, "speed_m_s": loop.speed,
            "mileage_km": run.mileage_km[-1], "outer_steps": len(run.mileage_km) - 1, "wheels": wheels,
            "valid": not problems, "problems": problems, "units": UNITS, "wall_time_s": run.wall_time,
            "largest_friction_use": run.friction_use,
            "config": run.config.to_toml()}
