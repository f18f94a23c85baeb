"""The lateral track flexibility's bookkeeping: its states, inertias and the analyses' per-body
split (the stability command named the critical mode's body with a KeyError on 'track1')."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from railwear.vehicle.analysis import mode_amplitudes
from railwear.vehicle.model import VehicleModel, load_vehicle_config

ROOT = Path(__file__).resolve().parents[3]


def test_the_track_states_come_after_the_bodies_and_carry_their_mass():
    config = load_vehicle_config(ROOT / "configs" / "vehicle_textbook.toml")
    flexible = config.model_copy(update={"track_flexibility": config.track_flexibility.model_copy(
        update={"lateral": True, "lateral_mass": 150.0})})
    rigid, model = VehicleModel(config), VehicleModel(flexible)
    n = rigid.n_wheelsets
    assert model.n_state == rigid.n_state + 2 * n  # a displacement and its rate per wheelset
    n_q = model.layout["n_q"]
    assert model.state_names[n_q - n:n_q] == tuple(f"track{i + 1}_y" for i in range(n))
    assert model.state_names[2 * n_q - n:2 * n_q] == tuple(f"track{i + 1}_dy" for i in range(n))
    assert np.all(model.inertias()[n_q - n:n_q] == 150.0)
    # a mode moving only the tracks is a track mode, in metres
    vector = np.zeros(model.n_state)
    vector[n_q - n] = 3e-4
    amplitudes = mode_amplitudes(model, vector)
    assert amplitudes["track1"] == 3e-4 and max(amplitudes, key=amplitudes.get) == "track1"
