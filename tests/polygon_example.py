"""The metro polygonisation example (configs/polygon_metro.toml) cut down for the unit tests of
the time-domain loop and its modal track, shared by tests/unit/polygon/."""

from __future__ import annotations

import tomllib
from pathlib import Path

from railwear.polygon.config import build_polygon_config

ROOT = Path(__file__).resolve().parents[1]
METRO = ROOT / "configs" / "polygon_metro.toml"


def small_config(**loop):
    """The metro example on a short ring (16 bays, modes down to 1 m: 35 rail modes) for speed,
    with ``loop`` keys over its [loop] (128 nodes and 5 revolutions unless given)."""
    data = tomllib.loads(METRO.read_text())
    data["track"]["vertical"].update(bays=16, shortest_wavelength=1.0)
    data["spectrum"]["bay_positions"] = 8
    data["loop"].update({"nodes": 128, "revolutions": 5, **loop})
    return build_polygon_config(data, "test")
