"""Profile type: validation, spline geometry (normals, curvature), transforms, smoothing."""

import numpy as np
import pytest

from railwear.profiles import Profile, ProfileError


def circle_rail(radius=0.3, half_width=0.03, n=301):
    y = np.linspace(-half_width, half_width, n)
    return Profile(y, radius - np.sqrt(radius**2 - y**2), kind="rail", name="circle")


@pytest.mark.parametrize(
    "y, z, kw, match",
    [
        ([0, 1e-3, 2e-3], [0, 0, 0], {}, "at least 4"),
        ([0, 1e-3, 2e-3, np.nan, 4e-3], [0, 0, 0, 0, 0], {}, "point 3 is not finite"),
        ([0, 1e-3, 2e-3, 3e-3], [0, 0, 0], {}, "y has 4 values but z has 3"),
        ([0, 2e-3, 1e-3, 3e-3, 4e-3], [0, 1e-3, 2e-3, 3e-3, 4e-3], {}, "not strictly monotone"),
        ([0, 1e-3, 2e-3, 3e-3], [0, 0, 0, 0], {"kind": "axle"}, "kind must be"),
        ([0, 1e-3, 2e-3, 3e-3], [0, 0, 0, 0], {"smoothing": -1.0}, "smoothing must be >= 0"),
    ],
)
def test_invalid_profiles_raise_named_errors(y, z, kw, match):
    with pytest.raises(ProfileError, match=match):
        Profile(np.array(y, float), np.array(z, float), **kw)


def test_self_intersection_is_rejected_even_with_overhang_allowed():
    # a figure-eight-like polyline: segment 0-1 crosses segment 2-3
    y = np.array([0.0, 2.0, 2.0, 0.0, -1.0]) * 1e-3
    z = np.array([0.0, 2.0, 0.0, 2.0, 3.0]) * 1e-3
    with pytest.raises(ProfileError, match="intersects itself"):
        Profile(y, z, allow_overhang=True)


def test_overhang_is_accepted_when_allowed_and_visible_surface_is_the_top():
    # rail gauge corner undercut: y goes back while going down
    y = np.array([-30, -33, -35, -36, -35.5, -34.0]) * 1e-3
    z = np.array([0, 1, 3, 6, 9, 12]) * 1e-3
    p = Profile(y, z, kind="rail", allow_overhang=True)
    zv = p.height(np.array([-0.0345]))
    # two surface points lie above y = -34.5 mm; the visible one (rail top: smaller z) is near 3.9 mm
    assert zv[0] < 6e-3


def test_circle_curvature_and_outward_normals():
    """Curvature of an interpolated circle is 1/R (spline error O(h^2) ~ 1e-6 relative here)."""
    p = circle_rail()
    t = np.linspace(0.1, 0.9, 9) * p.length
    k = p.curvature(t)
    assert np.allclose(k, 1 / 0.3, rtol=1e-4)  # convex rail crown: positive
    ny, nz = p.normal(t)
    assert np.allclose(np.hypot(ny, nz), 1.0)
    assert np.all(nz < 0)  # rail normal points up out of the material (z downward)
    # normal points away from the circle centre (0, +R)
    y, z = p.evaluate(t)
    cy, cz = y - 0.0, z - 0.3
    assert np.allclose(ny, cy / 0.3, atol=1e-6) and np.allclose(nz, cz / 0.3, atol=1e-6)


def test_wheel_flange_like_arc_is_convex_for_the_wheel():
    u = np.linspace(-0.01, 0.01, 201)
    z = np.sqrt(0.012**2 - u**2)  # lowest point at u = 0 (z downward): a flange tip of R12
    p = Profile(u, z, kind="wheel")
    assert np.allclose(p.curvature(p.parameter_at([-0.005, 0.0, 0.005])), 1 / 0.012, rtol=1e-4)
    _, nz = p.normal(p.parameter_at([0.0]))
    assert nz[0] > 0.999  # wheel normal points down, out of the wheel


def test_transforms_commute_with_the_spline():
    """Chord-length splines are linear in the data: rotating the points rotates the curve."""
    p = circle_rail(n=41)
    ang = 0.05
    q = p.rotated(ang)
    t = np.linspace(0, p.length, 57)
    y, z = p.evaluate(t)
    c, s = np.cos(ang), np.sin(ang)
    yq, zq = q.evaluate(t)
    assert np.allclose(yq, c * y - s * z, atol=1e-15) and np.allclose(zq, s * y + c * z, atol=1e-15)
    m = p.mirrored().mirrored()
    assert np.allclose(m.y, p.y) and np.allclose(m.z, p.z)
    assert np.allclose(p.shifted(1e-3, 2e-3).height(np.array([1e-3])), p.height(np.array([0.0])) + 2e-3)


def test_smoothing_reduces_curvature_noise():
    rng = np.random.default_rng(4)
    y = np.linspace(-0.03, 0.03, 301)
    z = 0.3 - np.sqrt(0.3**2 - y**2) + rng.normal(0, 2e-6, y.size)  # 2 um measurement noise
    rough = Profile(y, z)
    smooth = rough.with_smoothing(1e-9)
    t = np.linspace(0.2, 0.8, 200) * rough.length
    err_rough = np.std(rough.curvature(t) - 1 / 0.3)
    err_smooth = np.std(smooth.curvature(t) - 1 / 0.3)
    assert err_smooth < 0.2 * err_rough
    assert np.max(np.abs(smooth.height(y[50:-50]) - z[50:-50])) < 2e-5  # shape kept to 20 um
