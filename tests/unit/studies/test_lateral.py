"""The lateral study: collection stages with undamped q4 (Fig. 12), axial wear vs damping (Fig. 15)."""

import numpy as np

from railwear.studies.lateral import TreadGrid, axial_distribution, collection_stages

GRID = TreadGrid(nodes=128)


def test_an_early_window_gives_a_wrong_pattern_on_another_scale():
    stages = collection_stages(window=20.0, grid=GRID)
    windows, errors, means = stages["windows"], stages["errors"], stages["means"]
    # Before one lateral period (1.69 s = 2 pi sqrt(m/k4)) the contact has not swept the
    # tread: far from the final pattern, with a higher peak (Fig. 12 a).
    assert windows[0] < stages["lateral_period"]
    assert errors[0] > 0.3
    assert np.max(means[0]) > 1.5 * np.max(stages["final"])
    # After many lateral periods the running mean is within a few per cent of the final one.
    late = windows > 10 * stages["lateral_period"]
    assert np.all(errors[late][:-1] < 0.05)


def test_less_damping_spreads_the_wear_wider_along_the_axis():
    damped = axial_distribution(514.0, window=30.0, grid=GRID)
    lighter = axial_distribution(257.0, window=30.0, grid=GRID)
    # Random pulses of zero mean: the distribution is centred on the tread (within a cell).
    assert abs(damped["centre"]) < GRID.lateral_spacing and abs(lighter["centre"]) < GRID.lateral_spacing
    # Lateral variance ~ 1/d4 for white-noise forcing (width ratio sqrt 2); the pulses are
    # not quite white: at least 15 % wider with half the damping (measured 32 %).
    assert lighter["width"] > 1.15 * damped["width"]
