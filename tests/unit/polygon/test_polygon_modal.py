"""The modal time-domain integrator (railwear.polygon.modal, kernel.collect_modal) against slow
references: quadrature, scipy's solve_ivp (DOP853, tight tolerances) on the full track's numpy
equations, and the track's own receptance."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad, solve_ivp
from scipy.optimize import brentq

from railwear.polygon.loop import AxleOnTrack, WheelOnTrack
from railwear.polygon.modal import mode_step, reduce_track, wheel_step
from railwear.surfaces.periodic import PeriodicSplineSurface

import polygon_example

def small_config(**loop):
    """The shared small metro config with one wheel unless ``loop`` says otherwise."""
    return polygon_example.small_config(**{"wheels": 1, **loop})


@pytest.mark.parametrize("lam", [-3.0 + 2000.0j, -1e-3 + 1e-2j, -500.0 + 0.0j])
def test_mode_step_is_the_exact_first_order_hold(lam):
    # eta' = lam eta + g(t), g linear from g0 to g1 over h: against quadrature (rel 1e-9)
    h, eta0, g0, g1 = 1e-4, 0.3 - 0.2j, 1.0 + 0.5j, -2.0 + 1.0j
    e, pq, q = mode_step(np.array([lam]), h)
    got = e[0] * eta0 + pq[0] * g0 + q[0] * g1

    def integrand(s, part):
        v = np.exp(lam * (h - s)) * (g0 + (g1 - g0) * s / h)
        return v.real if part == 0 else v.imag
    exact = np.exp(lam * h) * eta0 + quad(integrand, 0, h, args=(0,), epsabs=0, epsrel=1e-13)[0] \
        + 1j * quad(integrand, 0, h, args=(1,), epsabs=0, epsrel=1e-13)[0]
    assert abs(got - exact) <= 1e-9 * abs(exact)


def test_wheel_step_against_dop853():
    # m z'' = u - k z - c z', u linear over the step: the Van Loan matrices against DOP853 (rel 1e-9)
    m, k, c, h = 770.0, 1.7e6, 2e4, 2e-4
    ad, g0, g1 = wheel_step(m, k, c, h)
    x0, u0, u1 = np.array([1e-4, -2e-3]), 500.0, -300.0
    sol = solve_ivp(lambda t, x: [x[1], (u0 + (u1 - u0) * t / h - k * x[0] - c * x[1]) / m], (0, h), x0,
                    method="DOP853", rtol=1e-13, atol=1e-16)
    assert np.allclose(ad @ x0 + g0 * u0 + g1 * u1, sol.y[:, -1], rtol=1e-9, atol=1e-15)


def test_truncated_modes_plus_static_residual_give_the_receptance():
    # all modes kept: the modal receptance equals the track's (rel 1e-8, round-off of the eigen-solve);
    # modes above 800 Hz dropped for the static residual: within 2 % below 300 Hz (the dropped modes'
    # dynamic amplification there is (f / f_dropped)^2 < 15 % of their small static share)
    cfg = small_config()
    track = cfg.track.vertical.build()
    x = track.above_support() + 0.13
    f = np.array([20.0, 60.0, 150.0, 300.0])
    expected = track.receptance(x, f, residual=True)
    for cutoff, tol in ((1e5, 1e-8), (800.0, 0.02)):
        md = reduce_track(track, cutoff)
        i = int(round(x / md.spacing))
        xi = i * md.spacing
        exp_i = track.receptance(xi, f, residual=True)
        w = 2j * math.pi * f[:, None]
        pair = np.abs(md.lam.imag) > 0
        cb = md.c_val[i] * md.b_val[i]
        half = np.where(pair, 0.5, 1.0) * cb
        modal = (half / (w - md.lam) + np.where(pair, np.conj(half) / (w - np.conj(md.lam)), 0.0)).sum(axis=1)
        static_kept = np.real(np.sum(cb / (-md.lam)))
        got = modal + md.rho[i]
        assert np.allclose(got, exp_i, rtol=tol, atol=0), (cutoff, got, exp_i)
        assert static_kept + md.rho[i] == pytest.approx(1.0 / track.static_stiffness(xi), rel=1e-9)
    assert expected.shape == f.shape


def full_reference(cfg, deviation, t_end):
    """The same wheel on the full track (every ring mode and support) by DOP853: the numpy
    equations of VerticalTrack.derivative, the wheel, the Hertz contact in series with the
    track's constant residual (solved by brentq). Returns (z, N) at t_end."""
    axle = AxleOnTrack(cfg)
    track = axle.model.track
    spline = PeriodicSplineSurface(axle.r0 + deviation - deviation.mean())
    m = axle.model
    n_track = track.state_size
    speed = cfg.loop.speed
    rho = track.residual_compliance

    def force(delta):
        if delta <= 0:
            return 0.0
        return brentq(lambda n: n - axle.c_hertz * max(delta - rho * n, 0.0) ** 1.5, 0.0,
                      axle.c_hertz * delta ** 1.5, xtol=1e-9, rtol=1e-14)

    def rhs(t, y):
        x = axle._x0 + speed * t
        w = float(track.mode_shapes(x) @ y[:track.n_modes])
        r = float(spline.radius(np.array([speed * t / axle.r0]))[0])
        n = force(axle.delta_ref + (r - axle.r0) - y[n_track] - w)
        out = np.empty_like(y)
        out[:n_track] = track.derivative(y[:n_track], [x], [n])
        out[n_track] = y[n_track + 1]
        out[n_track + 1] = (n - m.static_load - m.primary_stiffness * y[n_track] - m.primary_damping * y[n_track + 1]) \
            / m.unsprung_mass
        return out

    wheel = WheelOnTrack(cfg, model=m)
    y0 = wheel.start().y
    sol = solve_ivp(rhs, (0.0, t_end), y0, method="DOP853", rtol=1e-10, atol=1e-14)
    y = sol.y[:, -1]
    x = axle._x0 + speed * t_end
    w = float(track.mode_shapes(x) @ y[:track.n_modes])
    r = float(spline.radius(np.array([speed * t_end / axle.r0]))[0])
    return y[n_track], force(axle.delta_ref + (r - axle.r0) - y[n_track] - w)


@pytest.mark.parametrize("cutoff, dt, tol", [(1e5, 1e-4, 2e-3), (1e5, 2e-4, 5e-3), (800.0, 1e-4, 1e-2)])
def test_modal_kernel_against_dop853_on_the_full_track(cutoff, dt, tol):
    # a 20 um order-7 wheel from the static state over 0.03 s (P2 and its transient, the bay
    # passing): the wheel's displacement and the contact force's departure from N_0 at the end
    # within tol of their dynamic size (4.2 kN) (measured: 0.10 % / 0.14 % at 1e-4 s, 0.37 % / 0.29 % at
    # 2e-4 s: the first-order hold's O(dt^2) error; cut at 800 Hz 0.26 % / 0.10 %: the static residual's)
    cfg = small_config(track_cutoff=cutoff, time_step=dt)
    nodes = cfg.loop.nodes
    deviation = 2e-5 * np.cos(7 * 2 * np.pi * np.arange(nodes) / nodes)
    t_end = 0.03
    z_ref, n_ref = full_reference(cfg, deviation, t_end)
    axle = AxleOnTrack(cfg)
    state = axle.start()
    coefficients = PeriodicSplineSurface(axle.r0 + deviation - deviation.mean()).coefficients[None, :].copy()
    axle.advance(state, coefficients, dt, int(round(t_end / dt)), 0)
    z, n = state.wheel[0, 0], state.wheel[0, 2]
    assert abs(n - n_ref) < tol * abs(n_ref - axle.n0), (n, n_ref)
    assert abs(z - z_ref) < tol * abs(z_ref), (z, z_ref)
