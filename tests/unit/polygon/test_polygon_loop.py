"""The time-domain wheel on the vertical track and the two-scale loop (railwear.polygon.loop, .kernel).

The independent reference is the linearised spectrum: a collection on R_0 + eps cos(n tau) minus
one on the round wheel gives the complex rate of order n, which must equal lambda_n of
railwear.polygon.model (a frequency-domain model, no time integration) for the same track.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from railwear.polygon.kernel import contact_force
from railwear.polygon.loop import AxleOnTrack, WheelOnTrack, initial_deviation, run_loop
from railwear.polygon.model import WheelTrackModel

from polygon_example import small_config


def test_contact_force_solves_hertz_in_series_with_a_compliance():
    # N = C (delta - rho N)^1.5 against brentq (rtol 1e-12); no contact for delta <= 0
    c, rho = 62e3 / 7.7e-5 ** 1.5, 1.1e-10
    for delta in (1e-6, 7.7e-5, 3e-4):
        exact = brentq(lambda n: n - c * max(delta - rho * n, 0.0) ** 1.5, 0.0, c * delta ** 1.5, xtol=1e-14, rtol=1e-14)
        assert contact_force(delta, c, rho) == pytest.approx(exact, rel=1e-12)
    assert contact_force(-1e-6, c, rho) == 0.0


def test_round_wheel_rests_at_the_static_load():
    # the start is the static state at a bay position: the force stays within 0.2 % of N_0 over 5
    # revolutions (the support passing moves it by ~0.06 %)
    cfg = small_config()
    c = one_wheel_collect(cfg, "modal")(np.zeros(cfg.loop.nodes), 0.1)
    n0 = cfg.vehicle.static_wheel_load
    assert abs(c.min_force / n0 - 1) < 2e-3 and abs(c.max_force / n0 - 1) < 2e-3
    assert np.allclose(c.load_factor, 1.0, atol=2e-3)


def one_wheel_collect(cfg, integrator):
    """collect(deviation, warmup) -> Collection of one wheel from the static start."""
    if integrator == "rk4":
        wheel = WheelOnTrack(cfg)
        return lambda dev, warm: wheel.collect(wheel.start(), dev, warm)
    axle = AxleOnTrack(cfg)
    return lambda dev, warm: axle.collect(axle.start(1), dev[None, :], warm)[0]


@pytest.mark.parametrize("order, integrator", [(5, "modal"), (7, "modal"), (9, "modal"), (7, "rk4")])
def test_time_domain_collection_gives_the_spectrum_rate(order, integrator):
    # lambda_n = -w_bar c_n(load factor(eps) - load factor(0)) / eps against the spectrum's lambda_n,
    # real and imaginary parts, within 2 % of |lambda_n| (measured 0.3-0.6 %: the moving contact
    # and the 5 revolutions' sample of the bay against 8 fixed positions; the modal integrator at its
    # automatic step, 2e-4 s, gives the same to 4 digits)
    cfg = small_config(integrator=integrator)
    collect = one_wheel_collect(cfg, integrator)
    nodes = cfg.loop.nodes
    tau = 2 * np.pi * np.arange(nodes) / nodes
    eps = 1e-5
    round_wheel = collect(np.zeros(nodes), 0.2)
    polygon = collect(eps * np.cos(order * tau), 0.2)
    coefficient = 2 * np.fft.rfft(polygon.load_factor - round_wheel.load_factor)[order] / nodes
    measured = -cfg.wear.radial_wear_rate * coefficient / eps
    expected = WheelTrackModel(cfg).rates(cfg.loop.speed, [order])[0]
    assert abs(measured - expected) < 0.02 * abs(expected), (measured, expected)


def test_loop_grows_the_initial_order_at_the_explicit_euler_rate_of_the_spectrum():
    # 4 outer steps of 500 km from 1 um of order 7: the amplitude grows by |1 + lambda ds| per step
    # (explicit Euler on the spectrum's lambda_7), within 2 % in the rate (measured 0.5 %)
    cfg = small_config(final_mileage_km=2000.0, step_km=500.0, wheels=1)
    run = run_loop(cfg)
    amplitudes, dominant, _ = run.orders()
    assert run.mileage_km == [0.0, 500.0, 1000.0, 1500.0, 2000.0] and not run.lift_off
    assert (dominant[:, 0] == 7).all()
    measured = math.log(amplitudes[-1, 0, 6] / amplitudes[0, 0, 6]) / 2.0
    lam = WheelTrackModel(cfg).rates(cfg.loop.speed, [7])[0]
    expected = math.log(abs(1 + lam * 0.5)) / 0.5
    assert measured == pytest.approx(expected, rel=0.02)


def test_initial_deviations():
    cfg = small_config(initial="random", initial_amplitude=1e-6, seed=3)
    a, b = initial_deviation(cfg, 0), initial_deviation(cfg, 1)
    assert a.shape == (128,) and not np.allclose(a, b)  # each wheel its own seed
    assert np.allclose(initial_deviation(small_config(initial="round"), 0), 0.0)
    with pytest.raises(ValueError, match="not resolved"):
        initial_deviation(small_config(initial_order=64), 0)


def test_trough_flat_and_eccentric_initial_shapes():
    # the trough is the disk benchmark's (depth h at its centre, zero beyond the half-width); the flat
    # is the haversine flat: -d at its centre, -d/2 a quarter-length away, 0 beyond l/2; eccentric: order 1
    from railwear.analysis.orders import harmonic_amplitudes

    r = 0.42
    trough = initial_deviation(small_config(initial="trough", trough_depth=5e-5, trough_half_width=0.4,
                                            trough_centre=math.pi), 0)
    tau = 2 * np.pi * np.arange(128) / 128
    assert trough[64] == pytest.approx(-5e-5, rel=1e-12) and np.all(trough[np.abs(tau - math.pi) >= 0.4] == 0.0)
    cfg = small_config(initial="flat", flat_length=0.16, flat_depth=2e-4, flat_centre=math.pi, nodes=256)
    flat = initial_deviation(cfg, 1)
    tau = 2 * np.pi * np.arange(256) / 256
    s = r * (tau - math.pi)
    assert flat[128] == pytest.approx(-2e-4, rel=1e-12)
    assert np.all(flat[np.abs(s) >= 0.08] == 0.0) and np.all(flat[np.abs(s) < 0.08] < 0.0)
    quarter = np.argmin(np.abs(s - 0.04))
    assert flat[quarter] == pytest.approx(-1e-4 * (1 + np.cos(2 * np.pi * s[quarter] / 0.16)), rel=1e-12)
    ecc = initial_deviation(small_config(initial="eccentric", initial_amplitude=3e-5), 0)
    amplitudes, _ = harmonic_amplitudes(ecc[None])
    assert amplitudes[0, 1] == pytest.approx(3e-5, rel=1e-9) and amplitudes[0, 2:].max() < 1e-15
    assert np.all(initial_deviation(small_config(initial="trough", initial_wheels="first"), 1) == 0.0)


def test_initial_shapes_refused_with_the_key_and_the_limit():
    from railwear.io.config import ConfigError

    with pytest.raises(ConfigError, match=r"loop.flat_depth = 0.002 m is deeper than the chord"):
        small_config(initial="flat", flat_length=0.05, flat_depth=2e-3)
    with pytest.raises(ValueError, match="loop.flat_length = 0.02 m is not resolved on loop.nodes = 128"):
        initial_deviation(small_config(initial="flat", flat_length=0.02, flat_depth=1e-5), 0)
    with pytest.raises(ValueError, match="loop.trough_half_width = 0.05 rad is not resolved"):
        initial_deviation(small_config(initial="trough", trough_half_width=0.05), 0)
    with pytest.raises(ConfigError, match="loop.initial"):
        small_config(initial="dent")
