"""Slow: the high-speed study (M = -2000 N m to lift-off against the base case)."""

import json

import pytest

from railwear.studies import high_speed

pytestmark = pytest.mark.slow


def test_high_speed_study(tmp_path):
    high_speed.run_study(tmp_path)
    facts = json.loads((tmp_path / "summary.json").read_text())
    # Outer step from the spectrum (Heun limit 0.0157 at M = -2000): the life is converged in the
    # step (halving it moves the life by less than 1 %).
    assert facts["outer_step_high"] < facts["heun_step_limit_high"]
    assert facts["life_high_half_step"] == pytest.approx(facts["life_high"], rel=0.01)
    # Second method: the adaptive scheme (error control, no step from the spectrum) agrees.
    assert facts["life_high_adaptive"] == pytest.approx(facts["life_high"], rel=0.01)
    assert facts["order_high_adaptive"] == 2
    # Base case: order 8 and lift-off near T = 4.4 (the foundation's measured life).
    assert facts["order_base"] == 8
    assert 3.5 < facts["life_base"] < 5.5
    # High speed: few humps (the spectrum's only unstable order, 2) and a shorter life.
    assert facts["order_high"] == 2
    assert facts["life_high"] < facts["life_base"] / 2
    # The default step (0.05, beyond the Heun limit) gives a spurious early lift-off.
    assert facts["life_high_default_step"] < 0.2 * facts["life_high"]
