"""Speed of the vehicle model, with references measured in the same run.

Prints, one core, for the shipped coach (configs/vehicle_s1002_uic60.toml, rigid and elastic
contact, Polach, spin degrees of freedom):
1. one bogie (``bogies = 1``) on tangent track with ORE B176 low-level irregularities at 40 m/s
   from 2 mm on every wheelset: simulated s per wall s of the compiled integrator, the
   integrator's accepted and rejected steps, and its right-hand side evaluations per simulated
   s beside those of scipy's Radau and LSODA on the model's plain-numpy reference
   (``model.rhs_reference``, same tolerances); target >= 60 simulated s per s, evaluations no
   more than the better of Radau and LSODA;
2. the car (``bogies = 2``), the same; target >= 25 simulated s per s.
A missed target is printed as missed (the gap is in docs/vehicle.md, "Limits"); the script
exits 0 so that the other benchmarks still run.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "configs" / "vehicle_s1002_uic60.toml"
TARGETS = {1: 60.0, 2: 25.0}
SIMULATED = {1: 1.0, 2: 0.5}
REFERENCE_TIME = 0.05  # s of fast time for scipy on the numpy reference (slow: ~1 ms per evaluation)


def model(bogies: int, contact: str = "rigid"):
    from railwear.io.config import read_toml
    from railwear.vehicle.model import VehicleModel, build_vehicle_config

    data = read_toml(CONFIG)
    data["vehicle"] = {"bogies": bogies}
    data["track"] = {"kind": "tangent", "irregularity": "ore-low"}
    data["normal"] = {"contact": contact}
    return VehicleModel(build_vehicle_config(data, source="bench", base_directory=CONFIG.parent), speed=40.0,
                        events=False)


def start(m) -> np.ndarray:
    y0 = m.centred_state()
    for i in range(m.n_wheelsets):
        y0[2 * i] = 2e-3
    return y0


def compiled(m, simulated: float) -> dict:
    from railwear.integrate.inner import InnerSettings, advance
    from railwear.integrate.inner_kernel import D_ACCEPTED, D_EVALUATIONS, D_REJECTED

    inner = m.config.inner
    settings = InnerSettings(method=inner.method, rtol=inner.rtol, atol=inner.atol, step=min(inner.step, m.max_step_hint))
    advance(m, m.surface, start(m), 0.0, settings, t_stop=0.02)  # compile / load the cache
    y = start(m)
    wall, cpu = time.perf_counter(), time.process_time()
    result = advance(m, m.surface, y, 0.0, settings, t_stop=simulated)
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    d = result.diagnostics
    return {"wall": simulated / wall, "cpu": simulated / cpu, "accepted": int(d[D_ACCEPTED]),
            "rejected": int(d[D_REJECTED]), "evaluations_per_s": d[D_EVALUATIONS] / simulated}


def scipy_evaluations(m, method: str) -> dict:
    from scipy.integrate import solve_ivp

    inner = m.config.inner
    wall = time.perf_counter()
    sol = solve_ivp(lambda t, y: m.rhs_reference(t, y)[0], (0.0, REFERENCE_TIME), start(m), method=method,
                    rtol=inner.rtol, atol=inner.atol * m.absolute_tolerance_scale)
    wall = time.perf_counter() - wall
    # Radau's finite-difference Jacobian (n evaluations each) is not in its nfev; LSODA's nfev
    # counts its Jacobian's evaluations already
    evaluations = sol.nfev + (sol.njev * m.n_state if method == "Radau" else 0)
    return {"ok": bool(sol.success), "evaluations_per_s": evaluations / REFERENCE_TIME,
            "wall": REFERENCE_TIME / wall}


def main() -> None:
    for bogies, contact in ((1, "rigid"), (1, "elastic"), (2, "rigid"), (2, "elastic")):
        m = model(bogies, contact)
        rate = compiled(m, SIMULATED[bogies])
        target = TARGETS[bogies]
        verdict = "met" if rate["wall"] >= target else ("met by CPU time" if rate["cpu"] >= target else "MISSED")
        print(f"vehicle, {bogies} bogie(s), coach on tangent with ORE low irregularities, 40 m/s, {contact} contact, "
              f"Polach, rtol {m.config.inner.rtol:g}, atol {m.config.inner.atol:g} of each state's scale:")
        print(f"  compiled integrator: {rate['wall']:.2f} simulated s per wall s ({rate['cpu']:.2f} per CPU s); "
              f"target >= {target:g}: {verdict} (ratio {rate['wall'] / target:.3f}, by CPU time "
              f"{rate['cpu'] / target:.3f}); {rate['accepted']} accepted, "
              f"{rate['rejected']} rejected steps; {rate['evaluations_per_s']:.0f} rhs evaluations per simulated s")
        if contact == "elastic":
            # the elastic numpy reference solves its normal contact with scipy's root per
            # evaluation: far too slow to integrate here; the rigid lines carry the comparison
            continue
        references = {method: scipy_evaluations(m, method) for method in ("Radau", "LSODA")}
        best = min(r["evaluations_per_s"] for r in references.values())
        for method, r in references.items():
            print(f"  scipy {method} on model.rhs_reference ({REFERENCE_TIME:g} s): {r['evaluations_per_s']:.0f} "
                  f"evaluations per simulated s (success {r['ok']}); compiled / this: "
                  f"{rate['evaluations_per_s'] / r['evaluations_per_s']:.2f}")
        print(f"  evaluations against the better of Radau and LSODA: {rate['evaluations_per_s'] / best:.2f} "
              f"(target <= 1: {'met' if rate['evaluations_per_s'] <= best else 'MISSED'})")


if __name__ == "__main__":
    main()
