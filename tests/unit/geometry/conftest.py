"""Shared wheelset fixtures for the geometry tests (session-scoped: each set-up takes ~1 s)."""

import pytest

from railwear.geometry import WheelsetGeometry
from railwear.profiles import circular_rail, circular_wheel, conical_wheel, s1002, uic60

TAN_G = 0.05  # cone 1:20
R_RAIL = 0.08  # circular rail crown [m]
R_WHEEL = 0.2  # circular wheel profile [m]


@pytest.fixture(scope="session")
def standard_geometry():
    return WheelsetGeometry(s1002(), uic60(), inclination=1 / 40)


@pytest.fixture(scope="session")
def cone_geometry():
    return WheelsetGeometry(conical_wheel(TAN_G), circular_rail(R_RAIL))


@pytest.fixture(scope="session")
def circles_geometry():
    return WheelsetGeometry(circular_wheel(R_WHEEL), circular_rail(R_RAIL))
