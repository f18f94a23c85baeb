"""Sensitivity of the benchmark's dominant order (T = 4.0) and life to the numerics.

Runs the disk benchmark (M = -225 N m) to lift-off for a Heun reference setting and one
change at a time: surface nodes n (1024 vs 4096), inner tolerance, outer scheme and step;
prints a table and writes it as CSV. Usage: python tools/benchmark_sensitivity.py [OUT.csv]
"""

from __future__ import annotations

import csv
import sys
import time

import numpy as np

from railwear.evolution.driver import Driver, build_simulation
from railwear.io.config import build_config

HEUN = {"scheme": "heun", "step": 0.05}
CASES = {
    "heun dT 0.05, n 1024, rtol 1e-9": {"outer": HEUN},
    "n = 4096": {"surface": {"nodes": 4096}, "outer": HEUN},
    "n = 256": {"surface": {"nodes": 256}, "outer": HEUN},
    "rtol 1e-8": {"inner": {"rtol": 1e-8, "atol": 1e-8}, "outer": HEUN},
    "rtol 1e-7": {"inner": {"rtol": 1e-7, "atol": 1e-7}, "outer": HEUN},
    "rtol 1e-10": {"inner": {"rtol": 1e-10, "atol": 1e-10}, "outer": HEUN},
    "heun dT 0.1": {"outer": {"scheme": "heun", "step": 0.1}},
    "heun dT 0.025": {"outer": {"scheme": "heun", "step": 0.025}},
    "euler dT 0.05": {"outer": {"scheme": "euler", "step": 0.05}},
    "euler dT 0.01": {"outer": {"scheme": "euler", "step": 0.01}},
    "adaptive (default, tol 2e-7 m)": {},
    "adaptive tol 5e-8 m": {"outer": {"tolerance": 5e-8}},
}


def run_case(overrides: dict) -> dict:
    data = {"outer": {"final_time": 10.0}}
    for section, values in overrides.items():
        data.setdefault(section, {}).update(values)
    started = time.perf_counter()
    outcome = Driver(build_simulation(build_config(data))).run()
    times = np.array([r["slow_time"] for r in outcome.rows])
    at_four = outcome.rows[int(np.argmin(np.abs(times - 4.0)))]
    return {
        "order_at_T4": int(at_four["dominant_order"]),
        "amplitude_at_T4_um": float(at_four["dominant_amplitude"] * 1e6),
        "life": outcome.life,
        "outer_rows": len(outcome.rows),
        "wall_s": time.perf_counter() - started,
    }


def main() -> None:
    out = sys.argv[1] if len(sys.argv) > 1 else "benchmark_sensitivity.csv"
    rows = []
    for name, overrides in CASES.items():
        result = run_case(overrides)
        rows.append({"case": name, **result})
        print(f"{name:44s} order(T=4) {result['order_at_T4']:2d}  A_dom(T=4) {result['amplitude_at_T4_um']:7.2f} um  "
              f"life {result['life']:.4g}  rows {result['outer_rows']:4d}  {result['wall_s']:.1f} s", flush=True)
    with open(out, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)


if __name__ == "__main__":
    main()
