"""Slow: Fourier, collection-window and random-ground studies end to end, at full resolution."""

import json

import pytest

from railwear.studies import collection_window, fourier, random_ground

pytestmark = pytest.mark.slow


def test_fourier_study(tmp_path):
    paths = fourier.run_study(tmp_path)
    assert all(p.exists() for p in paths)
    errors = json.loads((tmp_path / "summary.json").read_text())["errors"]
    for variant in ("full", "frozen_normal_force"):
        assert errors[variant]["bspline"]["max_relative"] < 0.01
        assert errors[variant]["trigonometric"]["max_relative"] > 0.25


def test_collection_window_study(tmp_path):
    collection_window.run_study(tmp_path)
    facts = json.loads((tmp_path / "summary.json").read_text())["polygon"]
    assert facts["first_window_max_error"] > 0.1
    assert facts["max_error_per_range_at_window"]["59 s"] < 0.02


def test_random_ground_study(tmp_path):
    random_ground.run_study(tmp_path)
    facts = json.loads((tmp_path / "summary.json").read_text())
    median = facts["median_rms_difference_W"]
    assert median[0] > 2 * median[1] > 4 * median[2]
