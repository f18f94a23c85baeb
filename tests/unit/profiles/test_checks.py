"""railwear.profiles.checks: size, shape, orientation and placement of wheel and rail profiles."""

from pathlib import Path

import numpy as np
import pytest

from railwear.io.profile_formats import read_profile
from railwear.profiles import Profile, ProfileError, s1002, uic60
from railwear.profiles.checks import check_points, check_shape, check_wheel_placement, placed_wheel

REAL = Path(__file__).parents[2] / "data" / "profiles"


@pytest.fixture(scope="module")
def worn():
    return read_profile(REAL / "worn_high_mileage.prw")


def test_standard_profiles_pass():
    for p in (s1002(step_mm=0.5), uic60(step_mm=0.5), uic60(1 / 40, step_mm=0.5), uic60(1 / 20, step_mm=0.5)):
        check_shape(p)
        check_points(p.y, p.z, p.kind, p.name)


@pytest.mark.parametrize("transform, words", [
    (lambda y, z: (-y, z), ["on the +y side", "mirrored in y", "MIRROR"]),
    (lambda y, z: (y, -z), ["upside down", "ZFIX"]),
    (lambda y, z: (-y, -z), ["mirrored in y and upside down", "MIRROR and ZFIX"]),
])
@pytest.mark.parametrize("make", [lambda: s1002(step_mm=0.5), lambda: uic60(step_mm=0.5)], ids=["S1002", "UIC60"])
def test_mirrored_or_upside_down_profiles_are_named(make, transform, words):
    p = make()
    y, z = transform(p.y, p.z)
    q = Profile(y, z, kind=p.kind, name="q")
    if p.kind == "rail" and transform(1.0, 1.0) == (-1.0, 1.0):
        check_shape(q)  # UIC60 is symmetric: mirrored it is the same rail
        return
    with pytest.raises(ProfileError) as info:
        check_shape(q, "q.csv", {"mirror": "MIRROR", "z": "ZFIX"})
    if p.kind == "rail":  # symmetric: mirrored and upside down is upside down
        words = ["upside down", "ZFIX"]
    for w in words:
        assert w in str(info.value), str(info.value)


def test_rail_given_as_wheel_and_wheel_given_as_rail():
    r, w = uic60(step_mm=0.5), s1002(step_mm=0.5)
    with pytest.raises(ProfileError, match="looks like a rail profile, not a wheel"):
        check_shape(Profile(r.y, r.z, kind="wheel", name="r"))
    with pytest.raises(ProfileError, match="no rail head"):
        check_shape(Profile(w.y, w.z, kind="rail", name="w"))


def test_rail_without_gauge_face_is_refused():
    r = uic60(step_mm=0.5)
    keep = r.y > -0.020  # the gauge face cut off: 1 mm below the top at y = -20 mm
    with pytest.raises(ProfileError, match=r"gauge side \(-y\) reaches only 1.0\d* mm below the top"):
        check_shape(Profile(r.y[keep], r.z[keep], kind="rail", name="cut"))


@pytest.mark.parametrize("factor, words", [(1e3, "1000x too large"), (1e-3, "1000x too small"),
                                           (25.4, "25.4x too large"), (1e6, "1e+06x too large")])
def test_size_slips_are_named(factor, words):
    w = s1002(step_mm=1.0)
    with pytest.raises(ProfileError) as info:
        check_points(w.y * factor, w.z * factor, "wheel", "w.csv", "read in mm")
    assert words in str(info.value) and "read in mm" in str(info.value)


def test_wheel_placement(worn):
    check_wheel_placement(s1002(step_mm=0.5), -0.070)
    check_wheel_placement(worn, 0.0)  # its flange back is at file y = 0 (docs/geometry.md)
    with pytest.raises(ProfileError, match="taping line at y = 0 mm, but the profile spans y = 3.93414"):
        check_wheel_placement(worn, -0.070)
    with pytest.raises(ProfileError, match="flange thickness"):
        check_wheel_placement(worn, 0.030)
    with pytest.raises(ProfileError, match="taping line at y = 70 mm"):
        check_wheel_placement(s1002(step_mm=0.5), 0.0)


KEY = "[profiles] wheel_flange_back_y"


def test_placed_wheel_moves_a_file_into_the_en13715_frame(worn):
    """The worn wheel's file has its origin at the flange back: placed with flange_back_y = 0 it
    moves by -70 mm (taping line at y = 0, flange back at -70 mm) and keeps its shape, so its
    EN 15313 measures in the new frame equal those measured in the file's own frame (taping
    line at 70 mm, flange back at 0). Tolerances: the points move by one float addition
    (round-off ~1e-17 m, 1e-15 allowed); the measures come from a spline refitted on the moved
    points, whose chord-length parameter is the same up to round-off (1e-9 m allowed)."""
    from railwear.profiles import flange_height, flange_thickness, qr_dimension

    placed = placed_wheel(worn, 0.0, where="worn.prw", key=KEY)
    assert placed.flange_back_y == -0.070
    np.testing.assert_allclose(placed.y, worn.y - 0.070, rtol=0.0, atol=1e-15)
    np.testing.assert_array_equal(placed.z, worn.z)
    assert flange_thickness(placed) == pytest.approx(flange_thickness(worn, 0.070, flange_back_y=0.0), abs=1e-9)
    assert flange_height(placed) == pytest.approx(flange_height(worn, 0.070), abs=1e-9)
    assert qr_dimension(placed) == pytest.approx(qr_dimension(worn, 0.070), abs=1e-9)
    # S1002 with its origin moved to the flange back comes back to S1002 (Sd 32.5 mm)
    s = s1002(step_mm=0.5)
    back = placed_wheel(s.shifted(0.070).with_flange_back_y(None), 0.0, key=KEY)
    np.testing.assert_allclose(back.y, s.y, rtol=0.0, atol=1e-15)
    assert flange_thickness(back) == pytest.approx(flange_thickness(s), abs=1e-9)
    assert flange_thickness(s) * 1e3 == pytest.approx(32.5, abs=0.01)
    assert placed_wheel(s) is s  # already in the frame, its own -70 mm


def test_placed_wheel_refuses_a_file_whose_origin_is_elsewhere(worn):
    """Without the key the worn wheel (y = 3.9..143 mm) would sit 70 mm off its rail: refused,
    naming the file, the key and what was assumed; a wrong key value is named too."""
    with pytest.raises(ProfileError, match=r"^worn.prw: \[profiles\] wheel_flange_back_y \(not given: default\) = -70 mm "
                                           r"puts the taping line at y = 0 mm, but the profile spans y = 3.93414 mm"):
        placed_wheel(worn, None, where="worn.prw", key=KEY)
    with pytest.raises(ProfileError, match=r"flange thickness 0.895223 mm with \[profiles\] wheel_flange_back_y = 30 mm"):
        placed_wheel(worn, 0.030, where="worn.prw", key=KEY)


def test_flange_measures_of_the_worn_wheel_are_in_range(worn):
    """EN 15313 measures with the flange back at y = 0: Sh 35.4 mm (worn flange, hollow tread),
    Sd 30.9 mm; both inside the accepted 15..45 / 15..40 mm."""
    from railwear.profiles import flange_height, flange_thickness

    assert flange_height(worn, 0.070) * 1e3 == pytest.approx(35.36, abs=0.01)
    assert flange_thickness(worn, 0.070, flange_back_y=0.0) * 1e3 == pytest.approx(30.89, abs=0.01)
    assert np.isfinite(worn.height(0.070)[0])


def test_profile_itself_bounds_its_extent_and_point_count():
    """Before a grid is sampled: a profile built in Python from mm values taken as m is refused
    (the wheelset search samples every 0.05 mm: 1 km would be 2e7 points per metre)."""
    w = s1002(step_mm=1.0)
    with pytest.raises(ProfileError, match="span 130 m; a wheel or rail profile spans less than 1 m"):
        Profile(w.y * 1e3, w.z * 1e3, kind="wheel", name="mm as m")
    y = np.linspace(-0.07, 0.06, 200_001)
    with pytest.raises(ProfileError, match="200001 points; a profile accepts at most 200000"):
        Profile(y, y * y, kind="wheel", name="dense")
