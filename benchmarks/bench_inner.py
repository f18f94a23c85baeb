"""Inner-loop speed on the disk benchmark, and the whole benchmark to lift-off.

Prints, measured in this run:
- railwear's compiled inner integrator (dopri5 at the default accuracy, with wear
  collection): simulated seconds per wall second;
- scipy's solve_ivp DOP853 on the same model at the same tolerances, with a plain
  Python right-hand side and scipy's periodic CubicSpline for r(tau);
- their ratio; and the wall time of the whole benchmark (M = -225 N m) to lift-off.
Targets (issue 2): >= 400 simulated s per wall s, >= 100x scipy, whole benchmark <= 5 s.
"""

from __future__ import annotations

import math
import tempfile
import time

import numpy as np
from scipy.integrate import solve_ivp
from scipy.interpolate import CubicSpline

from railwear.evolution.driver import Driver, build_simulation, summary
from railwear.integrate.inner import InnerSettings, advance
from railwear.io.config import benchmark_config
from railwear.io.results import ResultsStore
from railwear.models.disk import DiskModel
from railwear.surfaces.periodic import PeriodicSplineSurface, node_angles
from railwear.surfaces.shapes import trough_radius


def railwear_rate(model, surface, settings, simulated=20.0):
    y = model.initial_state(surface)
    advance(model, surface, y.copy(), 0.0, settings, t_stop=0.05, energy_bins=np.zeros(surface.n_nodes))  # warm
    energy = np.zeros(surface.n_nodes)
    started = time.perf_counter()
    result = advance(model, surface, y, 0.0, settings, t_stop=simulated, energy_bins=energy)
    wall = time.perf_counter() - started
    return simulated / wall, int(result.diagnostics[3])


def scipy_rate(model, values, settings, simulated=2.0):
    tau = node_angles(values.size)
    spline = CubicSpline(np.append(tau, 2 * math.pi), np.append(values, values[0]), bc_type="periodic")
    p = model.parameters
    weight = p.load + p.mass * p.gravity

    def rhs(t, y):
        radius = float(spline((-y[2]) % (2 * math.pi)))
        penetration = radius - y[1]
        normal = p.contact_stiffness * penetration**1.5 - p.contact_damping * y[4] if penetration > 0 else 0.0
        slip = y[3] + y[5] * radius
        friction = -p.friction_slope * normal * slip
        return [y[3], y[4], y[5], (friction - p.drag * abs(y[3]) * y[3]) / p.mass,
                (weight + normal) / p.mass, (p.moment + radius * friction) / p.inertia]

    y0 = model.initial_state(PeriodicSplineSurface(values))
    started = time.perf_counter()
    solution = solve_ivp(rhs, (0.0, simulated), y0, method="DOP853", rtol=settings.rtol,
                         atol=settings.atol * model.absolute_tolerance_scale,
                         max_step=model.max_step_hint)
    wall = time.perf_counter() - started
    return simulated / wall, solution.t.size


def whole_benchmark():
    config = benchmark_config(final_time=10.0)
    with tempfile.TemporaryDirectory() as directory:
        Driver(build_simulation(benchmark_config(final_time=0.05))).run()  # warm every kernel
        started = time.perf_counter()
        outcome = Driver(build_simulation(config), ResultsStore(directory)).run()
        wall = time.perf_counter() - started
    return wall, summary(outcome)


def main():
    model = DiskModel()
    values = trough_radius(node_angles(1024))
    surface = PeriodicSplineSurface(values)
    settings = InnerSettings()  # the default accuracy: dopri5, rtol = atol = 1e-9 (scaled)
    ours, our_steps = railwear_rate(model, surface, settings)
    theirs, their_steps = scipy_rate(model, values, settings)
    print(f"inner loop (dopri5, rtol {settings.rtol:g}, n = 1024, with collection): "
          f"{ours:8.0f} simulated s per wall s   (target >= 400; {ours / 400:.2f} x target)")
    print(f"scipy solve_ivp DOP853, same model and tolerances:          "
          f"{theirs:8.2f} simulated s per wall s")
    print(f"ratio railwear / scipy: {ours / theirs:8.0f} x   (target >= 100)")
    print(f"  steps per simulated s: railwear {our_steps / 20.0:.0f}, scipy DOP853 {their_steps / 2.0:.0f}")
    wall, figures = whole_benchmark()
    print(f"whole benchmark M = -225 N m to lift-off (life T = {figures['life']}, order "
          f"{figures['dominant_order']}, {figures['collections']} collections): {wall:.2f} s wall "
          f"(target <= 5 s; {wall / 5:.2f} x target)")


if __name__ == "__main__":
    main()
