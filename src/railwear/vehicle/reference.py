"""Plain-numpy reference of the vehicle right-hand side, for the conformance suite only.

Written independently of :mod:`railwear.models.vehicle_kernel`: bodies are records with their
degrees of freedom and heights, every suspension stage is one generic element acting between
a lower and an upper body (its forces and moments on both from the stage's deflections), the
contact of each wheelset is the wheelset's numpy reference
(:func:`railwear.wheelset.reference.reference_contact`), curvatures come from the wheelset
reference's track layout. Slow.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from railwear.models import wheelset_kernel as WK
from railwear.models import vehicle_kernel as VK
from railwear.wheelset import reference as WR

GRAVITY = WK.GRAVITY


@dataclass
class Body:
    """A body's displacements (y, psi, roll), their rates, height of its centre of gravity and
    where it is along the track; ``force``, ``yaw_moment``, ``roll_moment`` collect what acts on it."""

    y: float
    psi: float
    roll: float
    dy: float
    dpsi: float
    droll: float
    height: float
    x: float
    force: float = 0.0
    yaw_moment: float = 0.0
    roll_moment: float = 0.0
    extra: dict = field(default_factory=dict)


def _kappa(model, x):
    return WR._track(model.contact_model, x)


def stage(lower: Body, upper: Body, offset: float, height: float, model, stiffness: dict, static_load: float,
          lateral_extra=None, yaw_extra=None) -> dict:
    """One suspension stage between ``lower`` (at ``offset`` from the upper body's centre) and
    ``upper``: lateral spring-damper at ``height``, yaw and roll spring-dampers, the static load
    through it at the upper body's seats. Adds the forces to both bodies; returns the deflections."""
    v = model.speed
    k_off, _, dk_off = _kappa(model, lower.x - 2 * offset / 3)
    k_yaw, _, dk_yaw = _kappa(model, lower.x - offset / 2)
    seat_upper = upper.y + offset * upper.psi - offset**2 * k_off / 2 + (height - upper.height) * upper.roll
    seat_lower = lower.y + (height - lower.height) * lower.roll
    rate_upper = upper.dy + offset * upper.dpsi - offset**2 * dk_off * v / 2 + (height - upper.height) * upper.droll
    rate_lower = lower.dy + (height - lower.height) * lower.droll
    e, de = seat_upper - seat_lower, rate_upper - rate_lower
    yaw, dyaw = upper.psi - lower.psi - offset * k_yaw, upper.dpsi - lower.dpsi - offset * dk_yaw * v
    roll, droll = upper.roll - lower.roll, upper.droll - lower.droll
    lateral = stiffness["ky"] * e + stiffness["cy"] * de + (lateral_extra(e) if lateral_extra else 0.0)
    moment = stiffness["kpsi"] * yaw + stiffness["cpsi"] * dyaw + (yaw_extra(dyaw) if yaw_extra else 0.0)
    couple = stiffness["kroll"] * roll + stiffness["croll"] * droll
    # forces on the lower body (towards the upper one) and the opposite on the upper body
    lower.force += lateral
    lower.yaw_moment += moment
    lower.roll_moment += (height - lower.height) * lateral + couple + static_load * (seat_upper - lower.y)
    upper.force -= lateral
    upper.yaw_moment -= moment + offset * lateral
    upper.roll_moment += -(height - upper.height) * lateral - couple + static_load * (upper.height - height) * upper.roll
    return {"e": e, "lateral": lateral, "moment": moment, "couple": couple}


def reference_rhs(model, t: float, y: np.ndarray, packed: np.ndarray):
    """(dydt, aux) at (t, y) of the vehicle for the packed tables ``packed``."""
    c = model.config
    lay = model.layout
    n_q, n_w, n_b = lay["n_q"], lay["n_wheelsets"], c.vehicle.bogies
    v = model.speed
    names = model.state_names
    at = {name: float(value) for name, value in zip(names, y)}

    def state(prefix):
        return (at.get(prefix + "_y", 0.0), at.get(prefix + "_psi", 0.0), at.get(prefix + "_roll", 0.0),
                at.get(prefix + "_dy", 0.0), at.get(prefix + "_dpsi", 0.0), at.get(prefix + "_droll", 0.0))

    a, l = c.bogie.semi_wheelbase, c.car_body.bogie_semi_spacing
    bogie_x = [l, -l] if n_b == 2 else [0.0]
    x_body = v * t + bogie_x[0] + a  # the rear wheelset at V t
    r0 = c.wheelset.nominal_radius
    loads = c.static_loads()
    body = Body(*state("body"), height=c.car_body.height, x=x_body)
    rear = -(bogie_x[-1]) + 0.0  # the bogie positions measured from the rear bogie, exactly
    frames = [Body(*state(f"bogie{j + 1}"), height=c.bogie.height, x=v * t + ((bogie_x[j] + rear) + a))
              for j in range(n_b)]
    wheelsets = [Body(*state(f"wheelset{i + 1}"), height=r0,
                      x=v * t + ((bogie_x[i // 2] + rear) + ((a if i % 2 == 0 else -a) + a))) for i in range(n_w)]
    kppsi, cppsi = c.primary.yaw()
    kpphi, cpphi = c.primary.roll()
    primary = {"ky": c.primary.lateral_stiffness, "cy": c.primary.lateral_damping, "kpsi": kppsi, "cpsi": cppsi,
               "kroll": kpphi, "croll": cpphi}
    ksphi, csphi = c.secondary.roll()
    secondary = {"ky": c.secondary.lateral_stiffness, "cy": c.secondary.lateral_damping, "kpsi": c.secondary.yaw(),
                 "cpsi": c.secondary.yaw_damping, "kroll": ksphi, "croll": csphi}
    s = c.secondary

    def bump(e):
        excess = abs(e) - s.bump_stop_clearance
        if s.bump_stop_stiffness <= 0 or excess <= 0:
            return 0.0
        f = s.bump_stop_stiffness * (excess**2 / (2 * s.bump_stop_onset) if excess < s.bump_stop_onset
                                     else excess - s.bump_stop_onset / 2)
        return math.copysign(f, e)

    def damper(rate):
        if s.yaw_damper_damping <= 0:
            return 0.0
        f = s.yaw_damper_damping * s.yaw_damper_half_spacing * rate
        if s.yaw_damper_saturation > 0:
            f /= math.sqrt(1 + (f / s.yaw_damper_saturation) ** 2)
        return 2 * s.yaw_damper_half_spacing * f

    law = WR._law(model.contact_model)
    estimate = WR.get_law("polach") if c.creep.law == "fastsim" else law
    from railwear.geometry.tables import split_contact_tables

    per_wheelset = [WR._unpacked(t) for t in split_contact_tables(packed, n_w)]  # one table or one each
    aux = np.zeros(model.n_aux)
    spins = np.zeros(n_w)
    torques = c.wheelset_torques()
    events = []
    track_forces = []
    for i, ws in enumerate(wheelsets):
        ds = per_wheelset[i]
        frame = frames[i // 2]
        kappa, cant, _ = _kappa(model, ws.x)
        y_track, dy_track, _, dz_track, cross = WR._irregularity(model.contact_model, ws.x)
        rail_y, rail_dy = at.get(f"track{i + 1}_y", 0.0), at.get(f"track{i + 1}_dy", 0.0)
        shift, shift_rate = ws.y - y_track - rail_y, ws.dy - v * dy_track - rail_dy
        grid = ds["y"]
        sc = float(np.clip(shift, grid[0], grid[-1]))
        ws.roll = float(ds["roll_angle"](sc))
        ws.droll = float(ds["roll_angle"].derivative()(sc)) * shift_rate
        ws.force = ws.yaw_moment = ws.roll_moment = 0.0
        deflection = stage(ws, frame, a if i % 2 == 0 else -a, r0, model, primary, loads["primary"])
        omega = v / r0 + (at.get(f"wheelset{i + 1}_omega", 0.0))
        contact = WR.reference_contact(WR_config(model), ds, shift, shift_rate, ws.psi, ws.dy - rail_dy,
                                       ws.dpsi + v * kappa,
                                       omega, v, v * dz_track, loads["axle"], ws.roll_moment, law, estimate)
        unbalanced = c.wheelset.mass * (-v**2 * kappa + GRAVITY * (cant + cross))
        ws.force += contact["force_y"] + unbalanced
        track_forces.append(contact["force_y"])
        ws.yaw_moment += contact["moment_z"]
        spins[i] = contact["moment_spin"] + torques[i]
        base = VK.N_AUX_HEADER + i * VK.N_WHEELSET_BLOCK
        aux[base:base + WK.N_WHEELSET_RECORDS] = contact["block"]
        extras = [contact["roll"], shift, kappa, cant, unbalanced, deflection["lateral"], deflection["moment"],
                  ws.roll_moment, loads["axle"]]
        aux[base + WK.N_WHEELSET_RECORDS:base + VK.N_WHEELSET_BLOCK] = extras
        aux[VK.AUX_POWER] += contact["power"]
        if contact["off_table"]:
            events.append(WK.EVENT_OFF_TABLE)
        elif model.events_enabled:
            events.append(WR.reference_event(WR_config(model), contact, loads["axle"]))
    for j, frame in enumerate(frames):
        kb, cant_b, _ = _kappa(model, frame.x)
        frame.force += c.bogie.mass * (-v**2 * kb + GRAVITY * cant_b)
        if n_b == 2:
            upper = body
            offset = bogie_x[j]
        else:  # the guided half body: on the centre line at the pivot
            upper = Body(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, height=c.car_body.height, x=frame.x)
            offset = 0.0
        deflection = stage(frame, upper, offset, s.height, model, secondary, loads["secondary"],
                           lateral_extra=bump, yaw_extra=damper)
        if n_b == 1:
            carried = 0.5 * c.car_body.mass * (-v**2 * kb + GRAVITY * cant_b)
            frame.force += carried
            frame.roll_moment += carried * (c.car_body.height - c.bogie.height)
        base = VK.N_AUX_HEADER + n_w * VK.N_WHEELSET_BLOCK + j * VK.N_BOGIE_RECORDS
        aux[base:base + VK.N_BOGIE_RECORDS] = [deflection["lateral"], deflection["moment"], bump(deflection["e"]),
                                               damper(_relative_yaw_rate(model, frame, upper, offset)),
                                               deflection["e"]]
    if n_b == 2:
        kc, cant_c, _ = _kappa(model, body.x)
        body.force += c.car_body.mass * (-v**2 * kc + GRAVITY * cant_c)

    accelerations = {}
    for i, ws in enumerate(wheelsets):
        accelerations[f"wheelset{i + 1}_dy"] = ws.force / c.wheelset.mass
        accelerations[f"wheelset{i + 1}_dpsi"] = ws.yaw_moment / c.wheelset.yaw_inertia
    for j, frame in enumerate(frames):
        accelerations[f"bogie{j + 1}_dy"] = frame.force / c.bogie.mass
        accelerations[f"bogie{j + 1}_dpsi"] = frame.yaw_moment / c.bogie.yaw_inertia
        accelerations[f"bogie{j + 1}_droll"] = frame.roll_moment / c.bogie.roll_inertia
    flex = c.track_flexibility
    for i, force_y in enumerate(track_forces):
        rail_y, rail_dy = at.get(f"track{i + 1}_y", 0.0), at.get(f"track{i + 1}_dy", 0.0)
        accelerations[f"track{i + 1}_dy"] = (-force_y - flex.lateral_stiffness * rail_y
                                              - flex.lateral_damping * rail_dy) / flex.lateral_mass
    accelerations["body_dy"] = body.force / c.car_body.mass
    accelerations["body_dpsi"] = body.yaw_moment / c.car_body.yaw_inertia
    accelerations["body_droll"] = body.roll_moment / c.car_body.roll_inertia
    dydt = np.zeros(model.n_state)
    for k, name in enumerate(names):
        if k < n_q:
            dydt[k] = y[k + n_q]
        elif k < 2 * n_q:
            dydt[k] = accelerations[name]
        else:
            dydt[k] = spins[k - 2 * n_q] / c.wheelset.spin_inertia
    wheel_q = []
    for i in range(n_w):
        wheels = VK.N_AUX_HEADER + i * VK.N_WHEELSET_BLOCK + 4 * WK.N_CONTACT_RECORDS
        wheel_q += [aux[wheels + WK.W_Q], aux[wheels + WK.N_WHEEL_RECORDS + WK.W_Q]]
    aux[VK.AUX_NORMAL_FORCE] = min(wheel_q)
    aux[VK.AUX_CONTACT_ANGLE] = v * t / r0
    aux[VK.AUX_CONTACT_ANGLE_RATE] = v / r0 + at.get("wheelset1_omega", 0.0)
    aux[VK.AUX_LATERAL_POSITION] = aux[VK.N_AUX_HEADER + 2 * WK.N_CONTACT_RECORDS + WK.K_WHEEL]
    event = WK.EVENT_OFF_TABLE if WK.EVENT_OFF_TABLE in events else next((e for e in events if e), 0)
    aux[VK.AUX_EVENT] = float(event)
    return dydt, aux


def _relative_yaw_rate(model, lower: Body, upper: Body, offset: float) -> float:
    _, _, dk_yaw = _kappa(model, lower.x - offset / 2)
    return upper.dpsi - lower.dpsi - offset * dk_yaw * model.speed


def WR_config(model):
    """The wheelset view's config (contact options) of the vehicle."""
    return model.contact_model.config


def conformance_cases(cls):
    """Conformance fixtures: the textbook vehicle on cones (one and two bogies) and the coach on
    S1002/UIC60 with Polach, spin and roll, in a transition curve (curvature and cant ramps; one
    bogie also on ORE low-level irregularities; the car also with elastic contact and a
    lubricated flange); and the textbook car with every wheelset on its own cone (stacked tables)."""
    from railwear.models.base import ConformanceCase
    from railwear.vehicle.config import build_vehicle_config
    from railwear.wheelset.config import TrackSection

    rng = np.random.default_rng(19)
    textbook = {"profiles": {"kind": "conical", "conicity": 0.2},
                "creep": {"law": "kalker-linear", "f11": 1e7, "f22": 1e7, "spin": False,
                          "gravitational_stiffness": False},
                "wheelset": {"spin_dof": False}, "bogie": {"roll": False}, "car_body": {"roll": False}}
    curve = {"kind": "curve", "radius": 800.0, "cant": 0.1, "lead_in": 2.0, "transition_in": 30.0,
             "arc_length": 60.0, "transition_out": 30.0}
    coach = {"creep": {"law": "polach"}, "track": curve,
             "secondary": {"yaw_damper_damping": 2.0e5, "yaw_damper_saturation": 8.0e3, "bump_stop_stiffness": 2.0e6,
                           "bump_stop_clearance": 0.002}}
    cases = []
    for label, data in (("textbook-1", {**textbook, "vehicle": {"bogies": 1}}),
                        ("textbook-2", {**textbook, "vehicle": {"bogies": 2}}),
                        ("coach-1", {**coach, "vehicle": {"bogies": 1},
                                     "track": {**curve, "irregularity": "ore-low", "irregularity_length": 512.0}}),
                        ("coach-2", {**coach, "vehicle": {"bogies": 2}}),
                        ("coach-2-elastic", {**coach, "vehicle": {"bogies": 2}, "normal": {"contact": "elastic"},
                                             "creep": {"law": "polach", "flange_friction": 0.15}}),
                        ("coach-1-elastic-flexible-track", {**coach, "vehicle": {"bogies": 1},
                                                            "normal": {"contact": "elastic"},
                                                            "track_flexibility": {"lateral": True}})):
        config = build_vehicle_config(data)
        model = cls(config, speed=30.0)
        assert isinstance(model.track, TrackSection)
        n = model.n_state
        scale = model.absolute_tolerance_scale
        states = [rng.uniform(-3.0, 3.0, n) * scale for _ in range(3)]
        # the leading wheelset beyond the 12-mm table (the off_table event), the others off the
        # centred position (where S1002's two tread points trade places: a kink in the load share)
        off = states[0].copy()
        off[0] = 0.02
        states.append(off)
        tolerance = 1e-6 if label.startswith("textbook") else 1e-5
        cases.append(ConformanceCase(model=model, surface=model.surface, states=states, label=label,
                                     jacobian_rtol=tolerance, t=1.5))
    # every wheelset on its own tables (profile wear of a vehicle): cones of four conicities
    from railwear.geometry.tables import stack_contact_tables
    from railwear.wheelset.model import ContactTableSurface

    data = {**textbook, "vehicle": {"bogies": 2}}
    own = [cls(build_vehicle_config({**data, "profiles": {"kind": "conical", "conicity": c}}), speed=30.0).surface
           for c in (0.1, 0.2, 0.3, 0.4)]
    surface = ContactTableSurface(stack_contact_tables([o.coefficients for o in own]), own[0].dataset)
    model = cls(build_vehicle_config(data), speed=30.0, surface=surface)
    states = [rng.uniform(-3.0, 3.0, model.n_state) * model.absolute_tolerance_scale for _ in range(3)]
    cases.append(ConformanceCase(model=model, surface=surface, states=states, label="textbook-2-own-tables",
                                 jacobian_rtol=1e-6, t=1.5))
    return cases
