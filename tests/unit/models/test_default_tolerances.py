"""The wheelset's and the vehicle's default inner tolerances (``[inner]`` rtol 1e-6, atol 1e-4 of
each state's physical scale) against scipy's DOP853 at rtol 1e-9 on the same kernel, with the
frictional energy as an extra state (the conformance suite checks the kernel against the numpy
reference point by point; docs/wheelset.md, "The error norm", has the measurements at rtol 1e-12
on the numpy reference that chose the defaults)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

from railwear.integrate import inner_kernel
from railwear.integrate.inner import InnerSettings, advance

CONFIGS = Path(__file__).resolve().parents[3] / "configs"


def _default_settings(model) -> InnerSettings:
    inner = model.config.inner
    assert (inner.rtol, inner.atol) == (1e-6, 1e-4)
    return InnerSettings(**{**inner.model_dump(), "step": min(inner.step, model.max_step_hint)})


def _energy_reference(model, y0, t0, t1, crossing=False):
    """(state, frictional energy [J], t) at t1 from y0 at t0: DOP853 at rtol 1e-9 on the kernel;
    with ``crossing`` at the last upward zero crossing of y before t1 instead (t returned)."""
    n = model.n_state

    def rhs(t, z):
        dydt, aux = model.evaluate(t, z[:n], model.surface)
        return np.append(dydt, aux[0])

    def upward(t, z):
        return z[0]

    upward.direction = 1.0
    atol = np.append(1e-9 * model.absolute_tolerance_scale, 1e-6)
    sol = solve_ivp(rhs, (t0, t1), np.append(y0, 0.0), method="DOP853", rtol=1e-9, atol=atol,
                    events=upward if crossing else None, dense_output=crossing)
    assert sol.success
    t_end = float(sol.t_events[0][-1]) if crossing else t1
    z = sol.sol(t_end) if crossing else sol.y[:, -1]
    return z[:n], z[n], t_end


def _energy_default(model, y0, t0, t1, settings=None):
    """(state, frictional energy [J], evaluations per simulated s) at t1 with the compiled
    integrator at the default tolerances (or ``settings``)."""
    y = y0.copy()
    diagnostics = inner_kernel.new_diagnostics()
    result = advance(model, model.surface, y, t0, settings or _default_settings(model), t_stop=t1,
                     energy_bins=np.zeros(8), diagnostics=diagnostics)
    assert result.outcome.is_converged
    return y, diagnostics[inner_kernel.D_ENERGY], diagnostics[inner_kernel.D_EVALUATIONS] / (t1 - t0)


def test_default_tolerance_keeps_the_frictional_energy_of_flange_contact_hunting():
    """Soft suspension, 60 m/s, rigid contact: the limit cycle (8 Hz, 6.4 mm) with a flange impact
    every half cycle. From a state on the cycle (t = 1 s) to the last upward zero crossing of y
    before 1.2 s (1.17 s): the frictional energy (what the wear collection integrates)
    measured 5e-4 to 7e-4 off (from two start states 1e-7 m apart), the states 0.015 of their
    scales at the most (the flange impacts' timing); bounds with a margin of 3 to 4. The
    speed-up is the point of the defaults: a quarter of the old defaults' evaluations
    (measured 8,100-8,500 against 35,400 per simulated s)."""
    from railwear.io.config import read_toml
    from railwear.wheelset.config import build_wheelset_config
    from railwear.wheelset.model import WheelsetModel

    path = CONFIGS / "wheelset_s1002_uic60.toml"
    data = read_toml(path)
    data["wheelset"].update({"lateral_stiffness": 1.0e6, "longitudinal_stiffness": 1.0e6})
    model = WheelsetModel.from_config(build_wheelset_config(data, source="test", base_directory=path.parent),
                                      speed=60.0, events=False)
    y = model.centred_state()
    y[0] = 3e-3
    advance(model, model.surface, y, 0.0, InnerSettings(rtol=1e-7, atol=1e-9, step=1e-4), t_stop=1.0)
    assert np.max(np.abs(y[:2])) > 4e-3  # hunting: beyond the 3 mm of the start
    # the window ends where y crosses zero upwards, on the tread: a flange impact some
    # microseconds early or late at the end would weigh its 140 kW of power, not the accuracy
    reference, energy_reference, t_end = _energy_reference(model, y, 1.0, 1.2, crossing=True)
    assert t_end > 1.1
    ours, energy, evaluations = _energy_default(model, y, 1.0, t_end)
    assert abs(energy / energy_reference - 1.0) < 2e-3
    assert np.all(np.abs(ours - reference) / model.absolute_tolerance_scale < 0.06)
    _, _, old = _energy_default(model, y, 1.0, t_end, InnerSettings(rtol=1e-7, atol=1e-9, step=1e-4))
    assert evaluations < 0.35 * old


def test_default_tolerance_keeps_the_bogies_energy_and_forces_on_irregular_track():
    """The shipped coach's bogie (bogies = 1) on tangent track with ORE low irregularities at
    40 m/s from 2 mm on both wheelsets, 0.3 s: the frictional energy measured 2.9e-4 off (the
    integrator's quadrature of the power over its 2-ms steps: 6e-5 after 1 s; the old defaults
    2e-7), every contact's normal force at the end 2e-6 of the largest one; bounds with a
    margin of 3.4 and of 5 against the 0.3 % the forces reach along the run (docs/vehicle.md)."""
    from railwear.io.config import read_toml
    from railwear.vehicle.model import VehicleModel, build_vehicle_config

    path = CONFIGS / "vehicle_s1002_uic60.toml"
    data = read_toml(path)
    data["vehicle"] = {"bogies": 1}
    data["track"] = {"kind": "tangent", "irregularity": "ore-low"}
    model = VehicleModel(build_vehicle_config(data, source="test", base_directory=path.parent), speed=40.0,
                         events=False)
    y = model.centred_state()
    for i in range(model.n_wheelsets):
        y[2 * i] = 2e-3
    reference, energy_reference, _ = _energy_reference(model, y, 0.0, 0.3)
    ours, energy, _ = _energy_default(model, y, 0.0, 0.3)
    assert abs(energy / energy_reference - 1.0) < 1e-3
    normal = [contact.normal_force for contact in model.contacts]
    forces, forces_reference = model.aux(0.3, ours)[normal], model.aux(0.3, reference)[normal]
    assert np.max(np.abs(forces - forces_reference)) < 0.015 * np.max(forces_reference)
