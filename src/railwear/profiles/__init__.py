"""Wheel and rail cross-section profiles: smooth representations, normals, curvature, standard profiles (S1002, UIC60).

Convention: y [m] lateral, positive to the field side of a right wheel/rail (flange and gauge
face at -y); z [m] positive downward (wheel: radius increase; rail: depth below the origin).
"""

from .measures import flange_height, flange_thickness, flange_tip, gauge_point, qr_dimension
from .profile import Profile, ProfileError
from .shapes import circular_rail, circular_wheel, conical_wheel
from .standard import incline_rail, rail_top, s1002, s1002_radius_increase, uic60

__all__ = [
    "Profile", "ProfileError", "s1002", "s1002_radius_increase", "uic60", "incline_rail",
    "rail_top", "conical_wheel", "circular_rail", "circular_wheel", "flange_height", "flange_thickness", "flange_tip", "qr_dimension", "gauge_point",
]
