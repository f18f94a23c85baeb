"""The compiled inner integrator against scipy's DOP853, and its convergence order."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from railwear.integrate import inner, inner_kernel
from railwear.integrate.inner import InnerSettings, advance, solve
from railwear.models.disk import DiskModel
from railwear.models.kernels import point_kernel
from railwear.outcome import Status
from railwear.surfaces.periodic import PeriodicSplineSurface, TrigonometricSurface, node_angles
from railwear.surfaces.shapes import trough_radius


@pytest.fixture(scope="module")
def benchmark_setup():
    model = DiskModel()
    surface = PeriodicSplineSurface(trough_radius(node_angles(1024)))
    return model, surface, model.initial_state(surface)


def scipy_rhs(model, surface):
    params = model.parameter_array()
    aux = np.empty(model.n_aux)  # sized from the model (a literal 4 here once hid an out-of-bounds write)
    kernel = point_kernel(model.model_id)

    def f(t, y):
        dydt = np.empty(model.n_state)
        kernel(t, y, params, surface.kind, surface.coefficients, dydt, aux)
        return dydt

    return f


def test_agrees_with_scipy_dop853_after_two_seconds(benchmark_setup):
    model, surface, y0 = benchmark_setup
    scale = model.absolute_tolerance_scale
    reference = solve_ivp(scipy_rhs(model, surface), (0.0, 2.0), y0, method="DOP853",
                          rtol=1e-11, atol=1e-11 * scale).y[:, -1]
    ours = solve(model, surface, y0, 2.0, InnerSettings(rtol=1e-11, atol=1e-11))
    # Two independent methods at rtol 1e-11: over ~170 lightly damped vertical periods the
    # global error grows to ~1e-9 of each component's scale; 1e-8 leaves a margin.
    # (q1 is excluded: it never enters the forces and is controlled loosely on purpose.)
    difference = np.abs(ours - reference)[1:] / scale[1:]
    assert np.all(difference < 1e-8), difference
    # And the state moved: q3 turned about 19 revolutions.
    assert reference[2] == pytest.approx(-120.17, abs=0.01)


def test_lift_off_is_reported():
    model = DiskModel()
    surface = PeriodicSplineSurface(np.full(64, 0.5))
    y = model.initial_state(surface)
    y[4] = 2.0  # a violent upward velocity: the wheel jumps off the ground
    result = advance(model, surface, y, 0.0, InnerSettings(), t_stop=1.0)
    assert result.status == inner_kernel.EVENT
    assert result.diagnostics[inner_kernel.D_MIN_NORMAL] <= 0.0
    # The generic event status names the model's event 1, the disk's lift-off, and where.
    assert result.outcome.status is Status.EVENT
    assert result.outcome.event_code == 1 and result.outcome.event_name == "lift-off"
    assert result.outcome.event_time == result.t and 0.0 < result.t < 1.0
    assert result.outcome.event_position == pytest.approx(-y[2], abs=1e-12)


def test_chunk_ends_on_the_target_contact_angle(benchmark_setup):
    model, surface, y0 = benchmark_setup
    y = y0.copy()
    result = advance(model, surface, y, 0.0, InnerSettings(), target_angle=2 * math.pi * 3)
    assert result.status == inner_kernel.REACHED_TARGET
    assert -y[2] == pytest.approx(6 * math.pi, abs=2 * inner_kernel.ANGLE_TOLERANCE)


def _fixed_step_error(method_adaptive_off, h, model, surface, y0, reference, t_end):
    y = y0.copy()
    if method_adaptive_off == "rk4":
        advance(model, surface, y, 0.0, InnerSettings(method="rk4", step=h), t_stop=t_end)
    else:
        from railwear.integrate.tableaux import get_tableau

        tab = get_tableau("dopri5")
        inner_kernel.integrate_chunk(
            inner_kernel.kernel_tag(model.model_id, surface.kind, tab.code), model.n_aux, model.parameter_array(),
            surface.kind, surface.coefficients,
            tab.code, False, y, 0.0, h, t_end, np.inf,
            1e-9, 1e-9 * model.absolute_tolerance_scale, 10**8, np.inf, np.zeros(1), False,
            np.zeros((0, 3)), 0, 1, 4, inner_kernel.new_diagnostics(),
        )
    return np.max(np.abs(y - reference)[1:] / model.absolute_tolerance_scale[1:])


@pytest.mark.parametrize("method, expected_order", [("rk4", 4), ("dopri5", 5)])
def test_measured_convergence_order(method, expected_order):
    # A C-infinity surface (trigonometric fit of the trough), so the order is not cut by knots.
    model = DiskModel()
    surface = TrigonometricSurface(trough_radius(node_angles(256)), order=10)
    y0 = model.initial_state(surface)
    t_end = 0.2
    reference = solve(model, surface, y0, t_end, InnerSettings(rtol=1e-13, atol=1e-13))
    steps = [8e-4, 4e-4, 2e-4]
    errors = [_fixed_step_error(method, h, model, surface, y0, reference, t_end) for h in steps]
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    # Asymptotic regime: the observed order is within 0.3 of the method's order.
    assert np.all(np.abs(orders - expected_order) < 0.3), (errors, orders)


def test_settings_reject_bad_values():
    with pytest.raises(ValueError, match=r"(?s)InnerSettings.*rtol.*greater than 0.*-1\.0"):
        InnerSettings(rtol=-1.0)
    with pytest.raises(ValueError, match="unknown inner method 'euler'"):
        InnerSettings(method="euler")


def test_pi_step_control_agrees_with_scipy_dop853(benchmark_setup):
    """The proportional-integral controller (the wheelset's and vehicle's) on the disk: the same
    accuracy as the plain one against DOP853, and it really is another controller (other steps);
    the disk itself keeps the plain controller (its results stay bit for bit)."""
    model, surface, y0 = benchmark_setup
    assert DiskModel.pi_step_control is False
    pi_model = DiskModel()
    pi_model.pi_step_control = True
    scale = model.absolute_tolerance_scale
    reference = solve_ivp(scipy_rhs(model, surface), (0.0, 2.0), y0, method="DOP853",
                          rtol=1e-11, atol=1e-11 * scale).y[:, -1]
    settings = InnerSettings(rtol=1e-11, atol=1e-11)
    plain_y, pi_y = np.array(y0, dtype=float), np.array(y0, dtype=float)
    plain = advance(model, surface, plain_y, 0.0, settings, t_stop=2.0)
    pi = advance(pi_model, surface, pi_y, 0.0, settings, t_stop=2.0)
    # the tolerance and its reason as in test_agrees_with_scipy_dop853_after_two_seconds
    assert np.all(np.abs(pi_y - reference)[1:] / scale[1:] < 1e-8)
    assert plain.diagnostics[inner_kernel.D_ACCEPTED] != pi.diagnostics[inner_kernel.D_ACCEPTED]


def test_pi_step_control_in_flange_contact_hunting():
    """The wheelset's flange-contact hunting (soft suspension, 60 m/s, rigid contact: kinks and
    a jump in the right-hand side at contact switches), 0.2 s from a state on the limit cycle
    with the PI controller, against DOP853 at rtol 1e-12 on the same kernel (``model.rhs``; the
    conformance suite checks it against the numpy reference point by point). Errors relative
    to each component's scale (1 mm, 1 mrad and their rates at a 20-m wavelength), measured:
    4e-4 at rtol 1e-7 (the plain controller: 7e-4; the contact switches amplify the local
    errors), 7e-6 at rtol 1e-9 (it converges); bounds with a margin of 3 to 7."""
    from pathlib import Path

    from railwear.io.config import read_toml
    from railwear.wheelset.config import build_wheelset_config
    from railwear.wheelset.model import WheelsetModel

    path = Path(__file__).resolve().parents[3] / "configs" / "wheelset_s1002_uic60.toml"
    data = read_toml(path)
    data["wheelset"].update({"lateral_stiffness": 1.0e6, "longitudinal_stiffness": 1.0e6})
    model = WheelsetModel.from_config(build_wheelset_config(data, source="test", base_directory=path.parent),
                                      speed=60.0, events=False)
    assert model.pi_step_control
    y = np.array(model.centred_state(), dtype=float)
    y[0] += 3e-3
    advance(model, model.surface, y, 0.0, InnerSettings(rtol=1e-7, atol=1e-9, step=1e-4), t_stop=1.0)
    assert abs(y[0]) > 4e-3 or abs(y[1]) > 4e-3  # hunting: beyond the 3 mm of the start
    scale = model.absolute_tolerance_scale
    reference = solve_ivp(model.rhs, (1.0, 1.2), y, method="DOP853", rtol=1e-12, atol=1e-15 * scale).y[:, -1]
    for rtol, bound in ((1e-7, 1.5e-3), (1e-9, 5e-5)):
        ours = y.copy()
        result = advance(model, model.surface, ours, 1.0, InnerSettings(rtol=rtol, atol=1e-9, step=1e-4), t_stop=1.2)
        assert result.outcome.is_converged
        error = np.abs(ours - reference) / scale
        assert np.all(error < bound), (rtol, error)


def test_a_chunk_that_cannot_end_within_max_steps_fails_at_once():
    """At 1e-9 m/s the textbook wheelset's creep damping bounds the step to 2.2e-13 s
    (``max_step_hint``): a chunk of 2 ms needs 9e9 steps even at that bound, 900 times
    ``max_steps``; it fails with TOO_MANY_STEPS before integrating (it took 1e7 steps, 50 s,
    once the tolerances let such steps pass), the state untouched."""
    from pathlib import Path

    from railwear.wheelset.config import load_wheelset_config
    from railwear.wheelset.model import WheelsetModel

    config = load_wheelset_config(Path(__file__).resolve().parents[3] / "configs" / "wheelset_textbook.toml")
    model = WheelsetModel.from_config(config, speed=1e-9)
    settings = InnerSettings(rtol=1e-6, atol=1e-4, step=1e-4, max_steps=10**7)
    assert 0.002 > inner.HOPELESS_STEPS * model.max_step_hint * settings.max_steps
    y = model.initial_state()
    before = y.copy()
    result = advance(model, model.surface, y, 0.0, settings, t_stop=0.002)
    assert result.status == inner_kernel.TOO_MANY_STEPS and result.outcome.is_failure
    assert result.t == 0.0 and np.array_equal(y, before)
    assert result.diagnostics[inner_kernel.D_EVALUATIONS] == 0
