"""Benchmark: contact-geometry table of 401 lateral shifts, ~1000-point S1002 / UIC60 1:40.

Prints the numba table time (after warm-up, best of 5), the target (<= 0.1 s) and the ratio
against the plain numpy/scipy search (railwear.geometry.reference) measured in the same run.
"""

from __future__ import annotations

import time

import numpy as np

from railwear.geometry import WheelsetGeometry
from railwear.geometry.reference import reference_table
from railwear.profiles import s1002, uic60

TARGET_S = 0.1


def main() -> None:
    wheel = s1002(step_mm=0.154)
    rail = uic60(step_mm=0.112)
    geo = WheelsetGeometry(wheel, rail, inclination=1 / 40)
    shifts = np.linspace(-10e-3, 10e-3, 401)
    geo.table(shifts[:5])  # warm-up: numba compile / cache load
    best = np.inf
    for _ in range(5):
        geo._cache.clear()  # time the search, not the cache
        t0 = time.perf_counter()
        tb = geo.table(shifts)
        best = min(best, time.perf_counter() - t0)
    t0 = time.perf_counter()
    ref = reference_table(geo, shifts)
    t_ref = time.perf_counter() - t0
    err = np.max(np.abs(ref - tb["delta_r"].values))
    print(f"geometry table: {shifts.size} shifts, wheel {wheel.y.size} points, rail {rail.y.size} points")
    print(f"numba kernel: {best:.4f} s (target <= {TARGET_S} s) -> {'OK' if best <= TARGET_S else 'SLOW'}")
    print(f"numpy/scipy reference: {t_ref:.3f} s; ratio reference/kernel = {t_ref / best:.0f}x; "
          f"max |delta_r difference| = {err * 1e3:.2e} mm")


if __name__ == "__main__":
    main()
