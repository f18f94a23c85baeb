"""Benchmark: FASTSIM 50x50 per call (target <= 50 us) vs the numpy version; closed-form laws per call."""

from __future__ import annotations

import os
import time

import numpy as np
from numba import njit

from railwear.contact.creep_laws import (
    get_law,
    kalker_linear_kernel,
    polach_kernel,
    shen_hedrick_elkins_kernel,
    vermeulen_johnson_kernel,
)
from railwear.contact.fastsim import fastsim_flexibility_kernel, fastsim_kernel, fastsim_numpy
from railwear.contact.hertz import hertz_contact, hertz_kernel

A, B, N, MU, G, NU, V = 6.304e-3, 12.61e-3, 106.7e3, 0.33, 82e9, 0.28, 20.0
XI, ETA, PHI = 1.0e-3, 0.6e-3, 0.4
TARGET_US = 50.0


def per_call(fn, min_time=0.5):
    """Best of 5 runs of the mean time per call [s]; each run lasts about min_time/5."""
    fn()
    n = 1
    while True:
        t0 = time.perf_counter()
        for _ in range(n):
            fn()
        dt = time.perf_counter() - t0
        if dt > min_time / 5:
            break
        n *= 2
    best = dt / n
    for _ in range(4):
        t0 = time.perf_counter()
        for _ in range(n):
            fn()
        best = min(best, (time.perf_counter() - t0) / n)
    return best


@njit(cache=True)
def _loop_closed_form(which, xis, out):
    # Calls inside compiled code, as a wheelset right-hand side would make them.
    s = 0.0
    for k in range(xis.size):
        xi = xis[k]
        if which == 0:
            r = kalker_linear_kernel(xi, ETA, PHI, N, A, B, MU, G, NU, V)
        elif which == 1:
            r = vermeulen_johnson_kernel(xi, ETA, PHI, N, A, B, MU, G, NU, V)
        elif which == 2:
            r = shen_hedrick_elkins_kernel(xi, ETA, PHI, N, A, B, MU, G, NU, V)
        elif which == 3:
            r = polach_kernel(xi, ETA, PHI, N, A, B, MU, G, NU, V, 1.0, 1.0, 1.0, 0.0)
        else:
            r = polach_kernel(xi, ETA, PHI, N, A, B, MU, G, NU, V, 1.0, 0.4, 0.4, 0.6)
        s += r[0]
    out[0] = s


def main() -> None:
    # Timings scale with the CPU share: report the load so a slow figure can be read.
    print(f"load average (1 min) {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    nx = ny = 50
    arrays = [np.empty((ny, nx)) for _ in range(6)]
    flex = fastsim_flexibility_kernel(XI, ETA, PHI, A, B, G, NU)
    t_kernel = per_call(lambda: fastsim_kernel(XI, ETA, PHI, A, B, N, MU, flex, V, True, *arrays))
    t_numpy = per_call(lambda: fastsim_numpy(XI, ETA, PHI, A, B, N, MU, flex, V, True, nx, ny))
    print(f"fastsim 50x50 (numba kernel, preallocated fields): {t_kernel * 1e6:.1f} us/call, "
          f"target <= {TARGET_US:.0f} us ({'met' if t_kernel * 1e6 <= TARGET_US else 'NOT met'}), "
          f"numpy same algorithm {t_numpy * 1e6:.0f} us/call, speed-up x{t_numpy / t_kernel:.0f}")
    law = get_law("fastsim")
    t_py = per_call(lambda: law.forces(XI, ETA, PHI, N, A, B, MU, G, NU, V))
    print(f"fastsim 50x50 via CreepForceLaw.forces (validation + field object): {t_py * 1e6:.1f} us/call")

    xis = np.linspace(1e-4, 5e-3, 100_000)
    out = np.zeros(1)
    names = ["kalker-linear", "vermeulen-johnson", "shen-hedrick-elkins", "polach", "polach-falling"]
    for which, name in enumerate(names):
        _loop_closed_form(which, xis[:10], out)
        t = per_call(lambda: _loop_closed_form(which, xis, out), min_time=0.3) / xis.size
        lw = get_law(name)
        t_py = per_call(lambda: lw.forces(XI, ETA, PHI, N, A, B, MU, G, NU, V), min_time=0.3)
        print(f"{name}: {t * 1e9:.0f} ns/call inside numba (incl. Kalker coefficients), "
              f"{t_py * 1e6:.1f} us/call via the Python interface, ratio x{t_py / t:.0f}")

    t_hk = per_call(lambda: hertz_kernel(1.087, 1.667, N, 1.1e11), min_time=0.3)
    t_hs = per_call(lambda: hertz_contact(1.087, 1.667, N, 1.1e11), min_time=0.3)
    print(f"hertz: numba kernel {t_hk * 1e6:.2f} us/call, scipy version {t_hs * 1e6:.1f} us/call, "
          f"ratio x{t_hs / t_hk:.0f}")


if __name__ == "__main__":
    main()
