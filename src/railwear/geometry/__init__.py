"""Contact geometry: contact point search of wheel profiles on rail profiles, wheelset on track, tables, conicity inputs.

Main entry: :class:`WheelsetGeometry` (``.contact(y, yaw)``, ``.table(shifts)``).
"""

from .wheelset import (GeometryError, Jump, WheelsetGeometry, default_shifts, find_jumps,
                       flange_contact_onset)

__all__ = ["WheelsetGeometry", "GeometryError", "Jump", "default_shifts", "find_jumps", "flange_contact_onset"]
