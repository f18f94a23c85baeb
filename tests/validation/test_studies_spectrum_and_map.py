"""Slow: the growth-spectrum and polygonisation-map studies end to end (``make test-slow``)."""

import json
import math

import numpy as np
import pytest

from railwear.studies import growth_spectrum, polygonisation_map
from railwear.studies.common import read_csv

pytestmark = pytest.mark.slow


@pytest.mark.parametrize("moment, order", [(-225.0, 8), (-2000.0, 2)])
def test_growth_spectrum_study(tmp_path, moment, order):
    growth_spectrum.run_study(tmp_path, moment=moment, orders=range(1, 13))
    table = read_csv(tmp_path / "spectrum.csv")
    facts = json.loads((tmp_path / "summary.json").read_text())
    assert list(table["order"]) == list(range(1, 13))
    # The fastest-growing order is the highest one below the contact resonance (8.58 and 2.88).
    assert facts["dominant_order"] == order == math.floor(facts["resonance_order"])
    assert int(table["order"][np.argmax(table["growth_rate"])]) == order
    # Linearity (issue 3, item 5): halving eps moves no rate by more than 2 %.
    assert facts["max_linearity_deviation"] < 0.02
    # Without warm-up the free vibration biases the rates by a few per cent at most (measured 2 %).
    assert facts["max_transient_deviation"] < 0.1


def test_polygonisation_map_study(tmp_path):
    polygonisation_map.run_study(tmp_path)
    table = read_csv(tmp_path / "map.csv")
    speeds, orders = table["speed_m_s"], table["dominant_order"]
    assert np.all(np.diff(speeds) > 0)
    # The order never rises with speed and falls from 12 (72 km/h) to 2 (367 km/h).
    assert np.all(np.diff(orders) <= 0)
    assert orders[0] >= 3 * orders[-1]
    assert np.all(table["growth_rate"] > 0)
    assert np.all(orders == np.floor(table["resonance_order"]))
