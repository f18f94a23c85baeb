"""Contact geometry against exact plane-geometry answers (cone and circles on circular rails)."""

import numpy as np
import pytest
from scipy.optimize import fsolve

from railwear.analysis.conicity import equivalent_conicity

TAN_G = 0.05  # as in conftest.py: cone 1:20, circular rail R80, circular wheel R200
R_RAIL = 0.08
R_WHEEL = 0.2

GAUGE, FLANGE_BACK, R0 = 1.435, 1.360, 0.46
E0 = FLANGE_BACK / 2 + 0.070  # axle centre to the wheel profile origin
V_GAUGE = -np.sqrt(R_RAIL**2 - (R_RAIL - 0.014) ** 2)  # circular rail's point 14 mm below its top
B_RAIL = GAUGE / 2 - V_GAUGE  # track y of the rail crown


def _pose(y, phi, side):
    """Local-frame (mirrored for the left) lateral shift and roll."""
    s = 1.0 if side == "right" else -1.0
    return s * y, s * phi


def exact_cone(y, tan_g=TAN_G):
    """Cone (radius r0 - u tan g) tangent to circles (radius R_RAIL) on both sides: solve roll
    and axle height, return delta_r, roll and the right wheel's contact coordinate."""

    def line(y, phi, zc, side):
        yl, ph = _pose(y, phi, side)
        p0 = np.array([yl + E0 * np.cos(ph) - R0 * np.sin(ph), zc + E0 * np.sin(ph) + R0 * np.cos(ph)])
        d = np.array([np.cos(ph) + tan_g * np.sin(ph), np.sin(ph) - tan_g * np.cos(ph)])
        n = np.array([-d[1], d[0]]) / np.hypot(*d)
        if n[1] < 0:
            n = -n  # towards the rail (z downward)
        return p0, d, n

    def eqs(x):
        phi, zc = x
        out = []
        for side in ("right", "left"):
            p0, d, n = line(y, phi, zc, side)
            c = np.array([B_RAIL, R_RAIL])
            out.append((c - p0) @ n - R_RAIL)
        return out

    phi, zc = fsolve(eqs, [0.0, -R0], xtol=1e-13)
    rho = {}
    u = {}
    for side in ("right", "left"):
        p0, d, n = line(y, phi, zc, side)
        t = np.array([B_RAIL, R_RAIL]) - R_RAIL * n
        u[side] = (t - p0) @ d / (d @ d)
        rho[side] = R0 - u[side] * tan_g
    return rho["right"] - rho["left"], phi, u["right"]


def exact_circles(y):
    """Circular wheel profile (R_WHEEL) on circular rails: centres R_WHEEL + R_RAIL apart.
    Returns the roll and per side the contact's track y, wheel coordinate u and radius."""

    def centre(y, phi, zc, side):
        yl, ph = _pose(y, phi, side)
        zeta = R0 - R_WHEEL  # wheel profile circle centre below the axle
        return np.array([yl + E0 * np.cos(ph) - zeta * np.sin(ph), zc + E0 * np.sin(ph) + zeta * np.cos(ph)]), ph

    def eqs(x):
        phi, zc = x
        return [np.hypot(*(centre(y, phi, zc, s)[0] - [B_RAIL, R_RAIL])) - (R_WHEEL + R_RAIL) for s in ("right", "left")]

    phi, zc = fsolve(eqs, [0.0, -R0], xtol=1e-13)
    out = {}
    for side in ("right", "left"):
        w, ph = centre(y, phi, zc, side)
        n = (np.array([B_RAIL, R_RAIL]) - w) / (R_WHEEL + R_RAIL)  # wheel centre -> rail centre
        contact = np.array([B_RAIL, R_RAIL]) - R_RAIL * n
        u = R_WHEEL * (n[0] * np.cos(ph) + n[1] * np.sin(ph))  # normal in the wheelset frame
        out[side] = dict(track_y=contact[0], track_z=contact[1], u=u, rho=R0 + np.sqrt(R_WHEEL**2 - u**2) - R_WHEEL)
    return phi, out


@pytest.mark.parametrize("y", [-8e-3, -3e-3, -0.5e-3, 0.0, 1e-3, 4e-3, 9e-3])
def test_cone_on_circular_rail_matches_plane_geometry(cone_geometry, y):
    c = cone_geometry.contact(y)
    dr, phi, u_right = exact_cone(y)
    # tolerance 1e-9 m: golden-section refinement to ~1e-11 m and Hermite sampling error of the
    # circle (h = 0.05 mm, R = 80 mm) far below that
    assert float(c["delta_r"]) == pytest.approx(dr, abs=1e-9)
    assert float(c["roll_angle"]) == pytest.approx(phi, abs=1e-9)
    assert float(c["wheel_contact"].sel(side="right")) == pytest.approx(u_right, abs=1e-7)


def test_cone_delta_r_is_two_y_tan_gamma_up_to_the_roll_correction(cone_geometry):
    """Klingel: dr = 2 y tan(g). The rigid solution also rolls the wheelset (roll = -dr / 2b),
    which moves the contact along the cone by r0 roll and, the cone's slope changing by the
    roll, along the circular rail by R_rail roll: dr = 2 y tan(g) / (1 - (r0 + R_rail) tan(g) / b)
    to first order (b = 0.759 m), i.e. 3.7 % more here. Both statements are checked."""
    y = np.linspace(-6e-3, 6e-3, 25)
    tb = cone_geometry.table(y)
    dr = tb["delta_r"].values
    nz = y != 0
    ratio = dr[nz] / (2 * y[nz] * TAN_G)
    b = B_RAIL - R_RAIL * TAN_G  # half the distance between the contact points
    assert np.allclose(ratio, 1 / (1 - (R0 + R_RAIL) * TAN_G / b), rtol=1e-3)  # first-order closed form (second-order terms ~ 3e-4)
    assert np.all(np.abs(ratio - 1) < 0.04)
    # the equivalent conicity of this dr(y) is tan(g) with the same roll factor
    te = equivalent_conicity(y, dr, 3e-3)
    assert te == pytest.approx(TAN_G / (1 - (R0 + R_RAIL) * TAN_G / b), rel=1e-3)


@pytest.mark.parametrize("y", [-6e-3, -2e-3, 0.0, 3e-3, 7e-3])
def test_circular_wheel_on_circular_rail_contact_position_and_angle(circles_geometry, y):
    c = circles_geometry.contact(y)
    phi, ex = exact_circles(y)
    assert float(c["roll_angle"]) == pytest.approx(phi, abs=1e-9)
    for side in ("right", "left"):
        row = c.sel(side=side)
        sign = 1.0 if side == "right" else -1.0
        assert float(row["wheel_contact"]) == pytest.approx(ex[side]["u"], abs=1e-7)
        assert float(row["track_y"]) == pytest.approx(sign * ex[side]["track_y"], abs=1e-7)
        assert float(row["track_z"]) == pytest.approx(ex[side]["track_z"], abs=1e-9)
        assert float(row["rolling_radius"]) == pytest.approx(ex[side]["rho"], abs=1e-9)
        assert float(row["rail_curvature_lateral"]) == pytest.approx(1 / R_RAIL, rel=1e-3)
        assert float(row["wheel_curvature_lateral"]) == pytest.approx(1 / R_WHEEL, rel=1e-3)


@pytest.mark.parametrize("y", [-5e-3, 0.0, 2e-3, 6e-3])
def test_circles_contact_angle_from_line_of_centres(circles_geometry, y):
    """sin(angle) = lateral offset of the centres / (R_WHEEL + R_RAIL) in track coordinates."""
    c = circles_geometry.contact(y)
    phi = float(c["roll_angle"])
    axle_z = -float(c["axle_height"])
    for side, s in (("right", 1.0), ("left", -1.0)):
        yl, ph = s * y, s * phi
        zeta = R0 - R_WHEEL
        wy = yl + E0 * np.cos(ph) - zeta * np.sin(ph)
        wz = axle_z + E0 * np.sin(ph) + zeta * np.cos(ph)
        expected = np.arctan2(B_RAIL - wy, R_RAIL - wz)  # > 0: wheel centre inboard of the rail centre
        assert float(c["contact_angle"].sel(side=side)) == pytest.approx(expected, abs=1e-7)


def test_symmetric_profiles_give_symmetric_tables(standard_geometry):
    y = np.linspace(-10e-3, 10e-3, 201)
    tb = standard_geometry.table(y)
    r, l = tb.sel(side="right"), tb.sel(side="left")
    # mirror: left at -y equals right at +y; roll and delta_r are odd. Tolerance 1e-9 m: the
    # solver's refinement, the warm start differs between the +y and -y sweeps
    for var, tol in (("wheel_contact", 1e-8), ("rolling_radius", 1e-9), ("contact_angle", 1e-6)):
        assert np.allclose(r[var].values, l[var].values[::-1], atol=tol), var
    assert np.allclose(tb["delta_r"].values, -tb["delta_r"].values[::-1], atol=1e-9)
    assert np.allclose(tb["roll_angle"].values, -tb["roll_angle"].values[::-1], atol=1e-9)
    assert abs(float(tb["delta_r"].sel(y=0.0, method="nearest"))) < 1e-12


def test_residual_gaps_are_closed(standard_geometry):
    tb = standard_geometry.table()
    assert np.nanmax(np.abs(tb["gap"].values)) < 1e-11
