"""Manchester contact benchmark track (1:40, gauge 1435, flange back 1360, r0 = 0.46 m):
generated S1002 / UIC60 against the benchmark's own profile files."""

from pathlib import Path

import numpy as np
import pytest

from railwear.analysis.conicity import equivalent_conicity
from railwear.geometry import WheelsetGeometry, find_jumps
from railwear.io.profile_formats import read_profile
from railwear.profiles import s1002, uic60

PROFILES = Path(__file__).parents[1] / "data" / "profiles"


@pytest.fixture(scope="module")
def tables():
    shifts = np.linspace(-10e-3, 10e-3, 401)
    generated = WheelsetGeometry(s1002(), uic60(), inclination=1 / 40)
    # the benchmark rail file is already inclined: no further inclination
    files = WheelsetGeometry(read_profile(PROFILES / "MBench_S1002_v3.prw"),
                             read_profile(PROFILES / "MBench_UIC60_v3.prr"), inclination=0.0)
    return generated, generated.table(shifts), files, files.table(shifts)


def test_generated_and_file_profiles_give_the_same_geometry(tables):
    """The profiles agree to 0.016 mm (rail) and 3e-5 mm (wheel); the contact geometry then
    agrees except within 0.1 mm of shift around a jump, where the two nearly equal minima may
    switch at a slightly different shift."""
    g, tg, f, tf = tables
    dr_g, dr_f = tg["delta_r"].values, tf["delta_r"].values
    jumps = [j.y_before for j in find_jumps(g, tg)]
    y = tg["y"].values
    away = np.all(np.abs(y[:, None] - np.array(jumps)[None, :]) > 0.1e-3, axis=1)
    assert np.max(np.abs(dr_g[away] - dr_f[away])) < 0.05e-3
    te_g = equivalent_conicity(y, dr_g, 3e-3)
    te_f = equivalent_conicity(y, dr_f, 3e-3)
    assert te_g == pytest.approx(te_f, abs=0.01)


def test_benchmark_track_jumps_are_mirror_symmetric(tables):
    g, tg, _, _ = tables
    jumps = find_jumps(g, tg)
    right = sorted(j.y_before for j in jumps if j.side == "right")
    left = sorted(-j.y_after for j in jumps if j.side == "left")
    assert len(right) == 3 and np.allclose(right, left, atol=1e-7)
