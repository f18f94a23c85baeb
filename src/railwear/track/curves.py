"""Quasi-static curving quantities of a curve's layout: cant deficiency and unbalanced lateral
acceleration, and the plausibility bound every curve case of a config must meet.

A curve run at a speed far above its balancing speed is almost always a unit slip (a speed in
km/h read as m/s: 60 km/h in a 1000-m curve with 100 mm cant is fine, 60 m/s there gives
2.9 m/s^2). The wheelset model would still run it, on its flange, and give exit 0 with wear
numbers of a case nobody meant; so configs refuse it (:func:`curve_speed_problem`).
"""

from __future__ import annotations

G = 9.81  # [m/s^2]
RAIL_SPACING = 1.5  # distance between the rail centres of standard gauge [m]

# Beyond this no line is laid out, even for tilting trains: EN 13803 and UIC 705 allow at most
# about 300 mm of cant deficiency (2.0 m/s^2 on standard gauge) for vehicles approved for high
# cant deficiency, 130-180 mm for others. The bound leaves a quarter more for studies.
MAX_UNBALANCED_ACCELERATION = 2.5  # [m/s^2], about 380 mm of cant deficiency on standard gauge

KMH = 3.6  # [km/h per m/s]


def cant_deficiency(speed: float, radius: float, cant: float, spacing: float = RAIL_SPACING,
                    gravity: float = G) -> float:
    """Cant deficiency h_d = V^2 s / (g R) - h [m] of a curve of radius R [m] and cant h [m] at
    speed V [m/s]; s [m] is the distance between the rail centres."""
    return speed ** 2 * spacing / (gravity * radius) - cant


def unbalanced_acceleration(speed: float, radius: float, cant: float, spacing: float = RAIL_SPACING,
                            gravity: float = G) -> float:
    """Unbalanced lateral acceleration in the track plane, g h_d / s = V^2/R - g h/s [m/s^2]
    (small cant angle), positive towards the outer rail."""
    return speed ** 2 / radius - gravity * cant / spacing


def curve_speed_problem(speed: float, radius: float, cant: float, spacing: float = RAIL_SPACING) -> str:
    """"" if a curve of radius [m] and cant [m] run at speed [m/s] is within
    :data:`MAX_UNBALANCED_ACCELERATION`; else what is wrong, with the speed it would be in km/h
    when that reading is within the bound."""
    a = unbalanced_acceleration(speed, radius, cant, spacing)
    if a <= MAX_UNBALANCED_ACCELERATION:
        return ""
    text = (f"speed {speed:g} m/s in a {radius:g}-m curve with {cant:g} m cant gives an unbalanced lateral "
            f"acceleration of {a:.3g} m/s^2 (cant deficiency {cant_deficiency(speed, radius, cant, spacing):.3g} m); "
            f"at most {MAX_UNBALANCED_ACCELERATION:g} m/s^2 is allowed (no line is laid out beyond about 2 m/s^2, "
            f"EN 13803)")
    if unbalanced_acceleration(speed / KMH, radius, cant, spacing) <= MAX_UNBALANCED_ACCELERATION:
        text += f" (it looks like km/h: the unit is m/s, e.g. {speed / KMH:.4g})"
    else:
        text += "; lower the speed or give a larger radius or cant"
    return text
