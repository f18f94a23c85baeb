"""The disk benchmark against what the paper reports (sec. 5): order 8, migration against
rolling, robustness to the outer step. The paper gives no life for M = -225 N m, so the
life is checked for its independence of the numerics, not against a number."""

import numpy as np
import pytest

from railwear.analysis.orders import harmonic_amplitudes, migration_rate
from railwear.evolution.driver import Driver, build_simulation
from railwear.io.config import build_config


def run(**outer):
    return Driver(build_simulation(build_config({"outer": outer}))).run()


def test_order_eight_emerges_and_migrates_against_rolling():
    outcome = run(scheme="heun", step=0.1, final_time=1.5)
    radii = np.array([r["radius"] for r in outcome.rows])
    times = np.array([r["slow_time"] for r in outcome.rows])
    amplitudes, phases = harmonic_amplitudes(radii)
    # Paper: "we obtain always a pattern with 8 maxima and minima".
    assert outcome.rows[-1]["dominant_order"] == 8
    # Order 8 grows while its neighbours do not (the unstable order).
    assert amplitudes[-1, 8] > 2 * amplitudes[0, 8]
    assert amplitudes[-1, 8] > 2 * max(amplitudes[-1, 7], amplitudes[-1, 9])
    # Paper: the pattern "moves around against rolling direction" (tau grows when rolling).
    assert migration_rate(times, phases[:, 8], 8) < 0


@pytest.mark.slow
def test_life_and_order_do_not_depend_on_the_outer_step():
    coarse = run(scheme="heun", step=0.05, final_time=10.0)
    fine = run(scheme="heun", step=0.025, final_time=10.0)
    for outcome in (coarse, fine):
        times = np.array([r["slow_time"] for r in outcome.rows])
        assert outcome.rows[int(np.argmin(np.abs(times - 4.0)))]["dominant_order"] == 8
        assert np.isfinite(outcome.life)
    # Paper: "pretty robust with respect to ... the time step of the outer loop". The life
    # is resolved to one outer step (0.05), so the two agree within that.
    assert abs(coarse.life - fine.life) <= 0.05 + 1e-9
