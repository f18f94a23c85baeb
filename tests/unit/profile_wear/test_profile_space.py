"""ProfileSpace: a move at the controller's smallest step far beyond max_depth stops the run."""

from __future__ import annotations

import numpy as np
import pytest

from railwear.profile_wear.run import CLAMPED_DEPTH_FACTOR, ProfileSpace
from railwear.integrate.outer import OuterStepError


def _space():
    return ProfileSpace(update=lambda state, depths, km: ("moved", km), max_depth=1.5e-4, min_step_km=1.0)


def test_a_move_at_the_smallest_step_far_beyond_max_depth_stops_with_the_remedy():
    # 986.5 mm per km (what [wear] scale = 1e6 gave on the example): at the 1-km lower bound
    # the controller would accept the step; the move is 6577 times max_depth
    with pytest.raises(OuterStepError) as err:
        _space().euler("state", {"wheel_left": np.array([0.0, 0.9865])}, 1.0)
    text = str(err.value)
    assert "min_step_km = 1 km" in text and "986.5 mm" in text and "6.58e+03 times" in text, text
    assert "[wear] scale" in text and "max_depth = 0.15 mm" in text


def test_moves_within_the_factor_or_above_the_smallest_step_are_applied():
    space = _space()
    within = 0.99 * CLAMPED_DEPTH_FACTOR * 1.5e-4
    assert space.apply("state", {"wheel_left": np.array([within])}, 1.0) == ("moved", 1.0)
    # above the lower bound the controller itself rejects and retries a too deep step
    assert space.euler("state", {"wheel_left": np.array([1.0])}, 2.0) == ("moved", 2.0)


def test_applied_depth_control_bounds_the_depth_the_update_moves_the_profile_by():
    """``[outer] depth_control = "applied"``: a collected band of sigma 0.5 mm under the update's
    2-mm Gaussian becomes a band of sigma sqrt(0.5^2 + 2^2) = 2.06 mm whose peak is 0.5 / 2.06 =
    0.2425 of the collected one (the convolution of two Gaussians, an independent result), so the
    step is 1 / 0.2425 times the collected control's, and the profile's largest move after the
    update is max_depth (to the curvature correction and the grid: 1 %)."""
    from railwear.geometry.wear_geometry import pair_state_from_sources
    from railwear.integrate.step_control import MaxDepthController
    from railwear.profile_wear.run import AppliedDepthControl, smoothed_depths
    from railwear.profiles.wear_state import WearUpdateSettings

    state = pair_state_from_sources("S1002", "UIC60", settings=WearUpdateSettings(smoothing_length=2e-3))
    wheel = state["wheel_left"]
    s0 = wheel.s[len(wheel.s) // 2]  # mid-tread, far from the ends (mirror boundaries)
    rates = {k: np.zeros(state[k].n) for k in state.names}
    rates["wheel_left"] = 1e-6 * np.exp(-0.5 * ((wheel.s - s0) / 0.5e-3) ** 2)  # [m/km]
    collected = MaxDepthController(max_depth=1.5e-4)
    applied = AppliedDepthControl(MaxDepthController(max_depth=1.5e-4), lambda d: smoothed_depths(state, d))
    step_c, step_a = collected.propose(rates), applied.propose(rates)
    ratio = 0.5 / np.hypot(0.5, 2.0)
    assert step_c == pytest.approx(150.0, rel=1e-9)
    assert step_a == pytest.approx(150.0 / ratio, rel=0.01)
    moved = state.worn({k: v * step_a for k, v in rates.items()}, step_a)
    assert np.max(np.abs(moved["wheel_left"].worn_depth())) == pytest.approx(1.5e-4, rel=0.01)
    # the controller accepts that increment and rejects twice its step
    assert applied.decide(step_a, {k: v * step_a for k, v in rates.items()}).accepted
    assert not applied.decide(2 * step_a, {k: v * 2 * step_a for k, v in rates.items()}).accepted
