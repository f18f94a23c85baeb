"""Dominant order, amplitude, phase and migration of a periodic radius."""

import numpy as np
import pytest

from railwear.analysis.orders import dominant_order, harmonic_amplitudes, migration_rate
from railwear.surfaces.periodic import node_angles


def test_dominant_order_amplitude_and_phase():
    tau = node_angles(1024)
    r = 0.5 + 3e-6 * np.cos(8 * tau - 0.7) + 1e-6 * np.cos(3 * tau)
    order, amplitude, phase = dominant_order(r)
    assert order == 8
    assert amplitude == pytest.approx(3e-6, rel=1e-12)
    assert phase == pytest.approx(0.7, abs=1e-12)
    amplitudes, _ = harmonic_amplitudes(r)
    assert amplitudes[0] == pytest.approx(0.5, rel=1e-15)


def test_migration_rate_sign_and_value():
    times = np.linspace(0, 2, 11)
    # crest at tau = phi/k moving towards smaller tau at 0.05 rad per unit T
    phases = 8 * (0.4 - 0.05 * times)
    assert migration_rate(times, phases % (2 * np.pi), 8) == pytest.approx(-0.05, rel=1e-10)
