"""Random-ground averaging: the difference from the ideal track shrinks with the window (paper Fig. 14)."""

import numpy as np
import pytest

from railwear.models.disk import DiskParameters
from railwear.studies.common import FixedWindow, StudyError, collect
from railwear.studies.random_ground import GroundSettings, ground_differences, lock_beat_times, rolled_per_revolution


def test_distance_per_revolution_matches_the_simulated_rolling():
    # Independent: the collector counts whole contact revolutions; speed * window / revolutions.
    result = collect(np.full(128, 0.5), settings=FixedWindow(warmup=1.0, window=10.0).settings())
    measured = result.speed * result.window / result.revolutions
    # The driving wheel slips backwards (s = -0.0425 m/s at 30 m/s): 0.142 % less than 2 pi R0.
    assert rolled_per_revolution(0.5) == pytest.approx(measured, rel=2e-6)
    assert rolled_per_revolution(0.5) == pytest.approx(np.pi * (1 - 0.0425 / 30.04), rel=2e-5)


def test_lock_beat_times_are_sorted_and_positive():
    lines = lock_beat_times(DiskParameters(ground_irregularity=2e-6, ground_seed=4), 0.5)
    assert len(lines) == 32
    assert all(a["beat_time"] >= b["beat_time"] > 0 for a, b in zip(lines, lines[1:]))
    with pytest.raises(StudyError):
        GroundSettings(irregularity=0.0)


def test_mean_power_on_random_ground_converges_to_the_ideal_track():
    settings = GroundSettings(seeds=(0, 1, 2, 3, 4, 5), nodes=256)
    result = ground_differences(settings, workers=2)
    median = result["median"]
    # Typical seed (median over six): the difference shrinks by >2 per decade of rolling time
    # (measured 0.043 -> 0.008 -> 0.0015 W: the multi-sine forcing is quasi-periodic, so it
    # averages out faster than 1 / sqrt(T)).
    assert median[0] > 2 * median[1] > 4 * median[2]
    cases = {c["seed"]: c for c in result["cases"]}
    for seed, case in cases.items():
        beat, gap = case["lines"][0]["beat_time"], case["resonance_gap"]
        if beat < 20.0 and gap > 0.5:
            # No ground line locked to the wheel within the window and none at the contact
            # resonance: the difference falls by >5 from 1 s to 100 s.
            assert case["rms_difference"][0] > 5 * case["rms_difference"][2], seed
    # Seed 4 has a line whose 10 wavelengths equal the rolled distance per revolution to 1.6e-5
    # (beat 707 s): predicted from the ground table, its 100 s difference is an order-10 pattern
    # that has hardly averaged out.
    locked = cases[4]
    assert locked["lines"][0]["order"] == 10 and locked["lines"][0]["beat_time"] > 300.0
    assert locked["last_difference_order"] == 10
    assert locked["rms_difference"][2] > 0.5 * locked["rms_difference"][1]
