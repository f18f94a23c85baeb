"""Speed of the wheelset model, with references measured in the same run.

Prints:
1. The wheelset on S1002/UIC60 1:40 (contact-table lookups) with Polach's creep law:
   simulated seconds per wall second of the compiled integrator (``model.simulate``),
   against scipy's ``solve_ivp`` (RK45 at the same tolerances) on the model's plain-numpy
   right-hand side ``model.rhs_reference`` (the same equations), and their ratio. The
   wheelset has a soft primary suspension (k_y = 1 MN/m, k_x = 1 MN/m per axle box) so that
   it hunts with flange contact at the benchmark speed (60 m/s): the expensive branch.
   Targets: >= 200 simulated s per wall s as shipped, >= 150 in flange-contact hunting (soft
   suspension), >= 50x the scipy/numpy reference. In the hunting case also the right-hand side
   evaluations per simulated s over one window of the established limit cycle (0.1 s from t =
   2 s), from the same state, of the compiled integrator and of scipy's RK45, Radau and LSODA on
   ``model.rhs_reference``: target no more than the better of Radau and LSODA. And the cost of
   one evaluation: CPU us per call of the wheelset kernel in a numba loop of 200,000 calls at
   states of the limit cycle, of Polach's law per loaded contact and of the table lookups,
   against the CPU us per evaluation of the integrated run and the budget the target leaves.
2. The same with FASTSIM (20 x 20 cells) per contact: target >= 20 simulated s per wall s.
3. A 60-speed bifurcation sweep (railwear.analysis.bifurcation, one pure Dask task per
   speed) on a LocalCluster with 1 and with 2 workers, measured in turns (best of 3, the
   machine is shared): target speed-up >= 1.8.
The runs are hunting above the critical speed from a lateral disturbance, so the flange
contacts are visited (the expensive part of the tables).
"""

from __future__ import annotations

import logging
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "configs" / "wheelset_s1002_uic60.toml"
TARGET_RATE_POLACH = 200.0
TARGET_RATE_HUNTING = 150.0  # the S1002 flange-contact hunting case
WINDOW_START, WINDOW = 2.0, 0.1  # s: the evaluation comparison on the limit cycle
TARGET_RATIO_SCIPY = 50.0
TARGET_RATE_FASTSIM = 20.0
TARGET_SPEEDUP = 1.8
SPEEDS = 60
REPEATS = 3
CALLS = 200_000  # calls per loop of the kernel-cost measurement
SWEEP_DURATION = 3.0  # s of fast time per run (two runs per speed: large and small disturbance)


SOFT = {"wheelset": {"lateral_stiffness": 1.0e6, "longitudinal_stiffness": 1.0e6}}  # hunting above ~56 m/s


def model_with(overrides: dict, speed: float, suspension: dict | None = None):
    """The S1002/UIC60 model with ``suspension`` and ``overrides`` ({section: {key: value}}), events off."""
    from railwear.io.config import read_toml
    from railwear.wheelset.model import WheelsetModel
    from railwear.wheelset.config import build_wheelset_config

    data = read_toml(CONFIG)
    for section, table in {**(SOFT if suspension is None else suspension), **overrides}.items():
        data.setdefault(section, {}).update(table)
    config = build_wheelset_config(data, source="bench", base_directory=CONFIG.parent)
    return WheelsetModel.from_config(config, speed=speed, events=False)


def disturbed(model, amplitude=3e-3):
    from railwear.analysis.stability import DISPLACEMENT_NAMES, state_index

    y0 = np.array(model.centred_state(), dtype=float)
    y0[state_index(model, DISPLACEMENT_NAMES)] += amplitude
    return y0


def _settings(model):
    from railwear.integrate.inner import InnerSettings

    inner = model.config.inner
    return InnerSettings(method=inner.method, rtol=inner.rtol, atol=inner.atol, step=min(inner.step, model.max_step_hint))


def _timed(function):
    """(result, wall s, CPU s of this process): the machine is shared, CPU time shows what we got."""
    wall, cpu = time.perf_counter(), time.process_time()
    result = function()
    return result, time.perf_counter() - wall, time.process_time() - cpu


def compiled_rate(model, simulated: float) -> dict:
    """Simulated s per wall s (and per CPU s) of one compiled inner.advance call, and of
    model.simulate sampled every 10 ms."""
    from railwear.integrate.inner import advance

    settings = _settings(model)
    y = disturbed(model)
    advance(model, model.surface, y.copy(), 0.0, settings, t_stop=0.05)  # compile / load the cache
    model.simulate(0.05, disturbed(model), 0.01)
    result, wall, cpu = _timed(lambda: advance(model, model.surface, y, 0.0, settings, t_stop=simulated))
    assert abs(result.t - simulated) < 1e-9, result.outcome
    _, wall_s, cpu_s = _timed(lambda: model.simulate(simulated, disturbed(model), 0.01))
    from railwear.integrate.inner_kernel import D_EVALUATIONS

    evaluations = int(result.diagnostics[D_EVALUATIONS])
    return {"wall": simulated / wall, "cpu": simulated / cpu, "sampled_wall": simulated / wall_s,
            "sampled_cpu": simulated / cpu_s, "evaluations_per_s": evaluations / simulated}


def scipy_rate(model, simulated: float) -> dict:
    from scipy.integrate import solve_ivp

    def rhs(t, y):
        return model.rhs_reference(t, y)[0]

    inner = model.config.inner
    sol, wall, cpu = _timed(lambda: solve_ivp(rhs, (0.0, simulated), disturbed(model), method="RK45", rtol=inner.rtol,
                                               atol=inner.atol * model.absolute_tolerance_scale))
    assert sol.success, sol.message
    return {"wall": simulated / wall, "cpu": simulated / cpu, "evaluations_per_s": sol.nfev / simulated}


def window_evaluations(model) -> dict:
    """Right-hand side evaluations per simulated s over [WINDOW_START, WINDOW_START + WINDOW] from
    the same state: the compiled integrator, and scipy's RK45, Radau and LSODA on the numpy
    reference at the same tolerances. Radau's finite-difference Jacobian is not in its nfev:
    n evaluations per Jacobian are added (LSODA's nfev counts its Jacobian's evaluations)."""
    from scipy.integrate import solve_ivp

    from railwear.integrate.inner import advance
    from railwear.integrate.inner_kernel import D_EVALUATIONS

    settings = _settings(model)
    y = disturbed(model)
    advance(model, model.surface, y, 0.0, settings, t_stop=WINDOW_START)
    end = WINDOW_START + WINDOW
    result = advance(model, model.surface, y.copy(), WINDOW_START, settings, t_stop=end)
    out = {"compiled": result.diagnostics[D_EVALUATIONS] / WINDOW}
    atol = settings.atol * model.absolute_tolerance_scale
    for method in ("RK45", "Radau", "LSODA"):
        sol = solve_ivp(lambda t, z: model.rhs_reference(t, z)[0], (WINDOW_START, end), y.copy(), method=method,
                        rtol=settings.rtol, atol=atol)
        assert sol.success, sol.message
        jacobian = sol.njev * model.n_state if method == "Radau" else 0
        out[method] = (sol.nfev + jacobian) / WINDOW
    return out


def limit_cycle_states(model, step: float = 5e-4):
    """(t, states) of the limit cycle: [WINDOW_START, WINDOW_START + WINDOW] every ``step`` s
    of model.simulate from the bench's 3 mm disturbance."""
    run = model.simulate(WINDOW_START + WINDOW, disturbed(model), step)
    keep = run.time.values >= WINDOW_START - 1e-9
    names = ("lateral_displacement", "yaw_angle", "lateral_velocity", "yaw_rate")
    return run.time.values[keep], np.ascontiguousarray(np.stack([run[n].values[keep] for n in names], axis=1))


def kernel_cost(model, calls: int = CALLS) -> dict:
    """CPU us per call, in numba loops of ``calls`` calls over the states of the limit cycle, of
    the wheelset kernel (``wheelset_rhs``: one right-hand side evaluation), of Polach's law
    (``polach_kernel``) at the loaded contacts of those states, and of the contact-table
    lookups of one evaluation (the row and 43 Hermite columns)."""
    from numba import njit

    from railwear.contact.creep_laws import polach_kernel
    from railwear.models import wheelset_kernel as K
    from railwear.table_layout import H_STEP, H_STRIDE, N_COLUMNS, ROW_PREFIX
    from railwear.table_lookup import table_cell, table_column

    @njit
    def rhs_loop(times, states, params, kind, table, n):
        dydt = np.zeros(states.shape[1])
        aux = np.zeros(K.N_AUX)
        total = 0.0
        for i in range(n):
            j = i % len(times)
            K.wheelset_rhs(times[j], states[j], params, kind, table, dydt, aux)
            total += dydt[2]
        return total

    @njit
    def polach_loop(c, n, shear, poisson, speed):
        total = 0.0
        for i in range(n):
            j = i % c.shape[0]
            total += polach_kernel(c[j, 0], c[j, 1], c[j, 2], c[j, 3], c[j, 4], c[j, 5], c[j, 6], shear, poisson, speed,
                                   1.0, 1.0, 1.0, 0.0)[1]
        return total

    @njit
    def lookup_loop(shifts, table, n):
        total = 0.0
        step = table[H_STEP]
        stride = int(table[H_STRIDE])
        for i in range(n):
            row0, frac, _ = table_cell(table, shifts[i % len(shifts)])
            for col in range(3):  # roll, its slope, the height's slope (as values here)
                total += table_column(table, row0, row0 + stride, frac, step, col)
            for k in range(4):  # ten columns per contact
                base = row0 + ROW_PREFIX + k * N_COLUMNS
                for col in range(10):
                    total += table_column(table, base, base + stride, frac, step, col)
        return total

    times, states = limit_cycle_states(model)
    params, table, kind = model.parameter_array(), model.surface.coefficients, model.surface.kind
    contacts = []
    for t, y in zip(times, states):
        aux = model.aux(t, y)
        for k in range(K.N_CONTACTS):
            rec = K.A_CONTACTS + k * K.N_CONTACT_RECORDS
            if aux[rec + K.K_NORMAL] > 0.0:
                contacts.append([aux[rec + K.K_XI], aux[rec + K.K_ETA], aux[rec + K.K_SPIN], aux[rec + K.K_NORMAL],
                                 aux[rec + K.K_SEMI_A], aux[rec + K.K_SEMI_B], model.config.creep.friction])
    contacts = np.array(contacts)
    shear, poisson = params[K.P_SHEAR], params[K.P_POISSON]

    def per_call(function, *args):
        function(*args[:-1], 100)  # compile
        best = np.inf
        for _ in range(3):  # the machine is shared: the best of three
            begun = time.process_time()
            function(*args)
            best = min(best, time.process_time() - begun)
        return best / args[-1] * 1e6

    return {"rhs": per_call(rhs_loop, times, states, params, kind, table, calls),
            "polach": per_call(lambda c, n: polach_loop(c, n, shear, poisson, model.speed), contacts, calls),
            "lookups": per_call(lookup_loop, states[:, 0].copy(), table, calls),
            "loaded": len(contacts) / len(times)}


def _line(label, rate, target=None):
    text = f"  {label}: {rate['wall']:.1f} simulated s per wall s ({rate['cpu']:.1f} per CPU s)"
    if target is not None:
        text += f" (target >= {target:g}; ratio to target {rate['wall'] / target:.2f}, by CPU time {rate['cpu'] / target:.2f})"
    return text + f"; {rate['evaluations_per_s']:.0f} rhs evaluations per simulated s"


def bench_single(speed: float) -> None:
    scenarios = [("as shipped (stiff primary suspension): a 3 mm disturbance decays", {}, 20.0, 2.0,
                  TARGET_RATE_POLACH),
                 ("soft primary suspension: hunting with flange contact", SOFT, 5.0, 0.1, TARGET_RATE_HUNTING)]
    for label, suspension, simulated, reference_time, target in scenarios:
        polach = model_with({"creep": {"law": "polach"}}, speed, suspension)
        print(f"wheelset S1002/UIC60 1:40, Polach, table lookups, V = {speed:g} m/s, {label} "
              f"({polach.config.inner.method}, rtol {polach.config.inner.rtol:g}, atol {polach.config.inner.atol:g} of "
              f"each state's scale):")
        rate = compiled_rate(polach, simulated)
        reference = scipy_rate(polach, reference_time)
        verdict = "met" if rate["wall"] >= target else ("met by CPU time" if rate["cpu"] >= target else "MISSED")
        print(_line("compiled integrator", rate, target) + f": {verdict}")
        print(f"  model.simulate sampled every 10 ms: {rate['sampled_wall']:.1f} simulated s per wall s "
              f"({rate['sampled_cpu']:.1f} per CPU s)")
        print(_line("scipy solve_ivp RK45 on model.rhs_reference (plain numpy, same model and tolerances)", reference))
        print(f"  ratio compiled / scipy: {rate['wall'] / reference['wall']:.0f}x by wall time, "
              f"{rate['cpu'] / reference['cpu']:.0f}x by CPU time (target >= {TARGET_RATIO_SCIPY:g}x; ratio to target "
              f"{rate['cpu'] / reference['cpu'] / TARGET_RATIO_SCIPY:.2f})")
        if suspension is SOFT:
            counts = window_evaluations(polach)
            best = min(counts["Radau"], counts["LSODA"])
            print(f"  rhs evaluations per simulated s on the limit cycle ({WINDOW:g} s from t = {WINDOW_START:g} s, same "
                  f"state): compiled {counts['compiled']:.0f}; scipy on model.rhs_reference: RK45 {counts['RK45']:.0f}, "
                  f"Radau {counts['Radau']:.0f}, LSODA {counts['LSODA']:.0f}; compiled / better of Radau and LSODA "
                  f"{counts['compiled'] / best:.2f} (target <= 1: {'met' if counts['compiled'] <= best else 'MISSED'})")
            cost = kernel_cost(polach)
            per_evaluation = 1e6 / (rate["cpu"] * rate["evaluations_per_s"])  # CPU us per evaluation of the run
            budget = 1e6 / (target * rate["evaluations_per_s"])
            print(f"  cost of one evaluation (numba loop of {CALLS} calls at states of the limit cycle, best of 3, CPU "
                  f"time): wheelset kernel {cost['rhs']:.3f} us; in it Polach's law {cost['polach']:.3f} us per loaded "
                  f"contact ({cost['loaded']:.2f} loaded contacts, two normal-force passes), the table lookups "
                  f"{cost['lookups']:.3f} us; the integrated run above spent {per_evaluation:.3f} us per evaluation "
                  f"(kernel share {cost['rhs'] / per_evaluation:.2f}); {target:g} per CPU s at its evaluation count "
                  f"needs <= {budget:.3f} us per evaluation (ratio {budget / per_evaluation:.2f})")
        fastsim = model_with({"creep": {"law": "fastsim", "fastsim_nx": 20, "fastsim_ny": 20}}, speed, suspension)
        rate_f = compiled_rate(fastsim, simulated / 10)
        print(_line("FASTSIM 20 x 20 per contact, compiled integrator", rate_f, TARGET_RATE_FASTSIM))


def _pool_warm(model) -> None:
    from railwear.analysis.bifurcation import warm_up

    warm_up(model)


def bench_sweep() -> None:
    """The sweep on Dask (1 and 2 workers) and, as the machine's own reference, the same speed
    tasks on a plain multiprocessing Pool (1 and 2 processes), measured in turns, best of 3."""
    from contextlib import ExitStack
    from dataclasses import asdict

    from executors import start_executors

    from railwear.analysis.bifurcation import BifurcationSettings, speed_case, warm_up
    from railwear.analysis.commands import run_on_client

    # The soft suspension: the sweep crosses the critical speed (~56 m/s) into flange hunting, as
    # a real bifurcation diagram does; with the shipped stiff suspension every run decays in a
    # few milliseconds of CPU and the sweep measures Dask's per-task overhead, not the model.
    model = model_with({"creep": {"law": "polach"}}, 40.0)
    speeds = np.linspace(20.0, 100.0, SPEEDS)
    warm_up(model)
    times = {key: np.inf for key in ("dask-1", "dask-2", "pool-1", "pool-2")}
    with ExitStack() as stack:
        clients, pools, seconds = start_executors(stack, warm_up, (model,), _pool_warm, (model,))
        print(f"bifurcation sweep: clusters and pools started and warmed up in {seconds:.1f} s")
        reference = None
        same = True
        for repeat in range(REPEATS):
            # another duration per repeat: new task keys, nothing served from memory
            settings = BifurcationSettings(duration=SWEEP_DURATION + 0.01 * repeat)
            for workers, client in clients.items():
                result = run_on_client(model, speeds, client, settings)
                times[f"dask-{workers}"] = min(times[f"dask-{workers}"], result.wall_time)
                if repeat == 0:
                    amplitudes = result.amplitude_large.tobytes()
                    same &= reference is None or amplitudes == reference
                    reference = amplitudes
            cases = [(model, float(v), asdict(settings)) for v in speeds]
            for n, pool in pools.items():
                begun = time.perf_counter()
                pool.map(speed_case, cases, chunksize=1)
                times[f"pool-{n}"] = min(times[f"pool-{n}"], time.perf_counter() - begun)
    speedup = times["dask-1"] / times["dask-2"]
    pool_speedup = times["pool-1"] / times["pool-2"]
    print(f"bifurcation sweep, {SPEEDS} speeds 20..100 m/s x 2 runs of {SWEEP_DURATION:g} s (soft primary suspension, "
          f"best of {REPEATS}): "
          f"1 worker {times['dask-1']:.2f} s, 2 workers {times['dask-2']:.2f} s; identical amplitudes on 1 and 2 "
          f"workers: {same}")
    print(f"  the same tasks on a plain multiprocessing Pool (no Dask): 1 process {times['pool-1']:.2f} s, "
          f"2 processes {times['pool-2']:.2f} s, speed-up {pool_speedup:.2f} (what the shared machine gave)")
    print(f"bifurcation sweep speed-up 1 -> 2 workers: {speedup:.2f} (target >= {TARGET_SPEEDUP}, cores {os.cpu_count()}, "
          f"load average {os.getloadavg()[0]:.1f}); ratio to target {speedup / TARGET_SPEEDUP:.2f}; "
          f"ratio to the plain Pool's {speedup / pool_speedup:.2f}")


if __name__ == "__main__":
    logging.getLogger("distributed").setLevel(logging.ERROR)
    if not CONFIG.is_file():
        print(f"bench_wheelset: {CONFIG} is missing: the wheelset model is not in this version")
        sys.exit(0)
    bench_single(60.0)
    bench_sweep()
