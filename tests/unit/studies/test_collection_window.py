"""Collection-window study: short windows give a wrong pattern; the error falls with the window."""

import numpy as np
import pytest

from railwear.studies.collection_window import POLYGON_AMPLITUDE, WindowSettings, mode_rate, study_wheels, window_errors
from railwear.surfaces.periodic import node_angles


def test_mode_rate_of_a_pure_mode():
    tau = node_angles(128)
    values = 0.5 + 1e-5 * np.cos(8 * tau)
    density = 19.0 - 2.0 * np.cos(8 * tau)  # dr/dT = -beta P_bar = +1e-5 cos(8 tau) (beta = 5e-6): rate 1 per T
    assert mode_rate(values, density) == pytest.approx(1.0, abs=1e-9)


def test_short_window_gives_a_wrong_pattern_on_the_polygon():
    wheel = study_wheels(256)["polygon"]
    assert np.ptp(wheel) == pytest.approx(2 * POLYGON_AMPLITUDE, rel=1e-3)
    r = window_errors(wheel, WindowSettings(nodes=256, longest=30.0))
    # One-revolution window (0.21 s) without warm-up: the pattern is off by >10 % of its range
    # (measured 17.5 %) and the apparent growth rate of the order-8 mode by >10 % (measured +22 %).
    assert r["windows"][0] < 0.25
    assert r["max_relative"][0] > 0.10
    assert abs(r["mode_rates"][0].real / r["reference_mode_rate"].real - 1) > 0.10
    # The running mean converges to the reference: the error at 30 s is <1/4 of the first one, and
    # the error decreases (on average over blocks: single revolutions wiggle) with the window.
    assert r["max_relative"][-1] < 0.25 * r["max_relative"][0]
    blocks = [np.mean(r["max_relative"][(r["windows"] > a) & (r["windows"] <= b)]) for a, b in ((0, 1), (1, 4), (4, 16), (16, 30))]
    assert all(x > y for x, y in zip(blocks, blocks[1:]))
    # The automatic window with the default 1 s warm-up stops on a small change per chunk although the
    # free vibration (decay time ~6 s) still biases it; a 20 s warm-up removes most of that bias.
    automatic = r["automatic"]
    assert automatic["warm-up 20 s, tol 1e-3"]["max_relative"] < 0.5 * automatic["default (warm-up 1 s, tol 1e-2)"]["max_relative"]
