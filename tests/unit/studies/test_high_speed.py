"""High-speed case: the outer step limit from the spectrum, and what breaking it does."""

import numpy as np
import pytest

from railwear.evolution.driver import Driver, build_simulation
from railwear.io.config import build_config
from railwear.studies.common import StudyError
from railwear.studies.high_speed import nice_step


def test_nice_step():
    assert nice_step(0.0157) == 0.005
    assert nice_step(0.03) == 0.01
    assert nice_step(1.19) == 0.05  # capped at the default step
    assert nice_step(0.0042) == 0.002
    with pytest.raises(StudyError):
        nice_step(0.0)


def _run(step, final_time):
    config = build_config({"model": {"moment": -2000.0}, "outer": {"scheme": "heun", "step": step, "final_time": final_time}})
    return Driver(build_simulation(config)).run()


def test_default_outer_step_is_unstable_at_high_speed():
    """The linear spectrum at M = -2000 N m has lambda_3 = -125 - 51i per unit T (order 3, just
    above the contact resonance). Heun's amplification |1 + z + z^2/2| at z = 0.05 lambda_3 is 17:
    with dT = 0.05 the order-3 content explodes and the wheel lifts off within a few steps; with
    dT = 0.005 (|z| = 0.68, inside the stability region) it does not."""
    z = 0.05 * complex(-125.0, -51.0)
    assert abs(1 + z + z * z / 2) > 10
    unstable = _run(0.05, 0.3)
    assert unstable.life <= 0.15
    assert unstable.rows[-1]["dominant_order"] == 3
    stable = _run(0.005, 0.3)
    assert np.isnan(stable.life)
    assert min(r["min_normal_force"] for r in stable.rows) > 0.75 * 52943.0
