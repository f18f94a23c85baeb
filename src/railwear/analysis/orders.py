"""Out-of-round orders of a periodic radius (polygonisation analysis).

The radius deviation r(tau) - mean(r) on a uniform grid is expanded as
sum_k A_k cos(k tau - phi_k). The dominant order is the k >= 1 with the largest A_k;
its phase drift in slow time gives the pattern's migration relative to the wheel.
"""

from __future__ import annotations

import math

import numpy as np


def harmonic_amplitudes(values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Amplitudes A_k [units of values] and phases phi_k [rad] for k = 0..n/2.

    values: samples on tau_i = 2 pi i / n; r(tau) = sum_k A_k cos(k tau - phi_k).
    """
    values = np.asarray(values, dtype=np.float64)
    n = values.shape[-1]
    spectrum = np.fft.rfft(values, axis=-1) / n
    amplitudes = 2.0 * np.abs(spectrum)
    amplitudes[..., 0] = np.abs(spectrum[..., 0].real)
    if n % 2 == 0:
        amplitudes[..., -1] /= 2.0
    phases = -np.angle(spectrum)
    return amplitudes, phases


def dominant_order(values: np.ndarray, max_order: int | None = None) -> tuple[int, float, float]:
    """(order k >= 1, amplitude A_k, phase phi_k) of the largest harmonic of ``values``."""
    amplitudes, phases = harmonic_amplitudes(values)
    top = amplitudes.shape[-1] - 1 if max_order is None else min(max_order, amplitudes.shape[-1] - 1)
    k = 1 + int(np.argmax(amplitudes[1 : top + 1]))
    return k, float(amplitudes[k]), float(phases[k])


def migration_rate(slow_times: np.ndarray, phases: np.ndarray, order: int) -> float:
    """Migration speed of an order-k pattern on the wheel [rad of wheel angle per slow-time unit].

    The crest of cos(k tau - phi) sits at tau = phi / k, so the pattern moves at
    (d phi / dT) / k. Rolling forward makes the contact angle tau increase: a negative
    rate means the pattern moves against the rolling direction (towards smaller tau).
    Phases are unwrapped before the least-squares slope is taken.
    """
    slow_times = np.asarray(slow_times, dtype=np.float64)
    phases = np.unwrap(np.asarray(phases, dtype=np.float64))
    if slow_times.size < 2:
        return math.nan
    slope = np.polyfit(slow_times, phases, 1)[0]
    return float(slope / order)


def peak_to_peak(values: np.ndarray) -> float:
    """max - min [units of values]."""
    return float(np.ptp(np.asarray(values)))
