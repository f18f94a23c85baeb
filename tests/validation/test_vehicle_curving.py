"""The shipped coach (configs/vehicle_s1002_uic60.toml) in steady curving, 150-5000 m with cant
deficiency: the balances of the whole vehicle that physics demands of any quasi-static curving.

* Lateral: the rails' lateral forces on the wheels equal the vehicle's mass times the
  uncompensated acceleration in the track plane, within 0.5 % (the bound set for it; the model
  meets it to 1e-5 since every suspension force is internal and the steady state is solved to
  1 N).
* Roll, about the track centre line at rail level: the wheels' vertical forces' moment equals
  the bodies' unbalanced forces at their heights plus their weights at their lateral offsets
  (vehicle/curving.py:curving_checks). The lateral contact forces act up to ~20 mm below the
  rail top (flange contact on the gauge corner), a moment the check leaves out: the tolerance is
  that depth times the lateral contact forces, plus 0.5 %.
* Load transfer: the outer wheel of every wheelset carries more than the inner one when the
  uncompensated acceleration exceeds 0.5 m/s^2 (the overturning moment of the body at 2 m
  dominates; at 0.3 m/s^2 the leading bogie's trailing wheelset is even, within 0.2 %), and,
  above 0.3 m/s^2, the total transfer is at least the simple estimate sum m a h / b0 less 10 %:
  the model's is larger, since flange contact moves the outer wheel's load to the flange root
  (lever ~0.72 m instead of 0.75 m) and the inner wheel's lateral creep force adds to the
  overturning moment (both in docs/vehicle.md).
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from railwear.vehicle.curving import vehicle_curving
from railwear.vehicle.model import VehicleModel, load_vehicle_config

ROOT = Path(__file__).resolve().parents[2]
RADII = [5000.0, 3000.0, 2000.0, 1000.0, 600.0, 400.0, 300.0, 250.0, 200.0, 150.0]
CONTACT_DEPTH = 0.02  # m: contact points lie at most this far below the rail top


@pytest.fixture(scope="module")
def coach():
    return VehicleModel(load_vehicle_config(ROOT / "configs" / "vehicle_s1002_uic60.toml"))


@pytest.fixture(scope="module")
def leading_bogie():
    """The coach's leading bogie under its guided half body (bogies = 1): the guide's pull and the
    secondary roll springs' couple against the locked body are external forces of the balances."""
    config = load_vehicle_config(ROOT / "configs" / "vehicle_s1002_uic60.toml")
    return VehicleModel(config.model_copy(update={"vehicle": config.vehicle.model_copy(update={"bogies": 1})}))


# uncompensated accelerations up to 1.2 m/s^2 (about 180 mm of cant deficiency, the range of
# service; at 2.5 m/s^2 second-order terms the check leaves out reach 2 % of the roll moment)
@pytest.mark.parametrize("layout", ["coach", "leading_bogie"])
@pytest.mark.parametrize("cant, speed", [(0.05, 15.0), (0.15, 18.0)])
def test_the_coach_balances_its_curving_forces(layout, cant, speed, request):
    result = vehicle_curving(request.getfixturevalue(layout), RADII, cant=cant, speed=speed)
    assert result.all_converged
    deficient = 0
    for check in result.checks:
        assert check["lateral_force_balance"] == pytest.approx(1.0, abs=5e-3), check
        rows = [r for r in result.rows if r["radius_m"] == check["radius_m"]]
        lateral = sum(abs(r["outer_lateral_force_N"]) + abs(r["inner_lateral_force_N"]) for r in rows)
        bound = CONTACT_DEPTH * lateral + 5e-3 * abs(check["body_moment_N_m"])
        assert abs(check["wheel_load_moment_N_m"] - check["body_moment_N_m"]) <= bound, check
        if check["uncompensated_acceleration_m_s2"] > 0.3:
            deficient += 1
            assert check["load_transfer_N"] >= 0.9 * check["load_transfer_estimate_N"] > 0, check
        if check["uncompensated_acceleration_m_s2"] > 0.5:  # every wheelset, not only in total
            for r in rows:
                assert r["outer_vertical_force_N"] > r["inner_vertical_force_N"], r
    assert deficient >= 3  # the cases do test the cant-deficient curves


def test_the_leading_wheelset_runs_on_its_flange_in_tight_curves(coach):
    """Curving of a two-axle bogie (Wickens 2003, ch. 8): in tight curves the leading wheelset
    runs on its outer flange, its angle of attack above the kinematic a/R of a bogie whose
    trailing axle is radial, and the trailing wheelset runs without flange contact."""
    result = vehicle_curving(coach, [600.0, 300.0, 150.0], cant=0.05, speed=15.0)
    for radius in (300.0, 150.0):
        lead = next(r for r in result.rows if r["radius_m"] == radius and r["wheelset"] == 1)
        trail = next(r for r in result.rows if r["radius_m"] == radius and r["wheelset"] == 2)
        assert lead["outer_flange_force_N"] > 1e4
        assert lead["yaw_angle_rad"] > coach.config.bogie.semi_wheelbase / radius
        assert trail["outer_flange_force_N"] == 0.0
    # and the angle of attack grows as the radius shrinks
    angles = [next(r for r in result.rows if r["radius_m"] == radius and r["wheelset"] == 1)["yaw_angle_rad"]
              for radius in (600.0, 300.0, 150.0)]
    assert angles[0] < angles[1] < angles[2]
    assert math.isfinite(angles[2])


def test_lateral_track_flexibility_moves_the_rails_and_keeps_the_curving_forces(leading_bogie):
    """On a laterally flexible track ([track_flexibility] lateral) quasi-static curving is the
    rigid track's, displaced: the wheel-rail geometry, hence the contact forces, are those of the
    rigid track: flange and vertical forces to 1 % and lateral forces to 3 % (the bounds set:
    the two wheelsets' tracks deflect differently, which turns the bogie a little), and every wheelset's track deflects by
    the net lateral force of its wheels over k_t (to 1 %: the rows' forces are the wheels' Y in
    the track plane; the steady state is solved to 1 N)."""
    config = leading_bogie.config
    flexible = VehicleModel(config.model_copy(update={
        "track_flexibility": config.track_flexibility.model_copy(update={"lateral": True})}))
    k_t = flexible.config.track_flexibility.lateral_stiffness
    radii = [300.0, 150.0]
    rigid = vehicle_curving(leading_bogie, radii, cant=0.05, speed=15.0)
    moved = vehicle_curving(flexible, radii, cant=0.05, speed=15.0)
    assert rigid.all_converged and moved.all_converged
    assert all(check["lateral_force_balance"] == pytest.approx(1.0, abs=5e-3) for check in moved.checks)
    for a, b in zip(rigid.rows, moved.rows):
        assert (a["radius_m"], a["wheelset"]) == (b["radius_m"], b["wheelset"])
        for key in ("outer_flange_force_N", "outer_vertical_force_N", "inner_vertical_force_N"):
            assert b[key] == pytest.approx(a[key], rel=1e-2, abs=50.0), (key, a, b)
        # the leading and trailing wheelsets' tracks deflect differently (0.45 and 0.2 mm at
        # R 150 m), which turns the bogie a little against its rails: 2 % on the trailing Y
        assert b["outer_lateral_force_N"] == pytest.approx(a["outer_lateral_force_N"], rel=3e-2, abs=50.0), (a, b)
        deflection = moved.states[b["radius_m"]][flexible.index(f"track{b['wheelset']}_y")]
        # each wheel's Y is positive towards its own flange: the net force outwards is Y_o - Y_i
        net = b["outer_lateral_force_N"] - b["inner_lateral_force_N"]
        assert -k_t * deflection == pytest.approx(net, rel=1e-2, abs=20.0), (deflection, b)  # outwards = -y
    assert max(abs(y[flexible.index("track1_y")]) for y in moved.states.values()) > 1e-4  # not all nil
