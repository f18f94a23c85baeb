"""Fourier study: order-10 trigonometric radius rings and misses the extrema; B-splines converge."""

import numpy as np
import pytest

from railwear.studies.common import FixedWindow, StudyError
from railwear.studies.fourier import FourierSettings, fourier_errors, local_extrema, power_densities, radius_approximation
from railwear.surfaces.periodic import node_angles


def test_local_extrema_counts_periodic_peaks_and_ignores_small_ripple():
    tau = node_angles(360)
    values = np.cos(3 * tau) + 0.001 * np.cos(40 * tau)
    maxima, minima = local_extrema(values, prominence=0.1)
    assert maxima.size == 3 and minima.size == 3
    assert sorted(np.degrees(tau[maxima]).round()) == [0.0, 120.0, 240.0]


def test_radius_fit_misses_the_trough_depth():
    fit = radius_approximation(FourierSettings())
    # The trough (75 um deep, 0.4 rad wide) needs orders well above 10: the fit reaches only
    # 42 um (measured) and rings around the circumference.
    assert fit["depth"] == pytest.approx(75e-6, rel=1e-9)
    assert fit["fitted_depth"] < 0.7 * fit["depth"]


def test_trigonometric_radius_fails_where_bsplines_converge():
    settings = FourierSettings(window=FixedWindow(warmup=20.0, window=20.0))
    errors = fourier_errors(power_densities(settings))
    for variant in ("full", "frozen_normal_force"):
        spline, trig = errors[variant]["bspline"], errors[variant]["trigonometric"]
        # n = 1024 against n = 4096: the spline is converged (measured 4e-5 of the range L2).
        assert spline["max_relative"] < 0.01
        # N = 10 misses the P_bar trough by a large part of the range (measured 46-47 %) ...
        assert trig["max_relative"] > 0.25
        assert trig["l2"] > 100 * spline["l2"]
        assert trig["trough_error"] > 0.2 * (trig["max"] / trig["max_relative"])
    # ... and rings: with frozen F_N the reference has one dip/peak, the order-10 wheel about ten.
    frozen = errors["frozen_normal_force"]["trigonometric"]
    assert frozen["reference_maxima"] == 1
    assert frozen["maxima"] >= 5
    # Vertical dynamics matter (paper sec. 4.3): frozen F_N differs from the full model by >10 % of the range.
    assert errors["frozen_vs_full"]["l2_relative"] > 0.05
    assert errors["frozen_vs_full"]["max_relative"] > 0.1


def test_reference_grid_must_be_a_multiple():
    with pytest.raises(StudyError, match="multiple"):
        FourierSettings(nodes=1000, reference_nodes=4096)
