"""Input errors of the contact-mechanics package."""

from __future__ import annotations

import math


class ContactInputError(ValueError):
    """A contact-mechanics input is out of its physical range; the message names it."""


def require_positive(value: float, name: str, where: str) -> float:
    """Return ``float(value)`` or raise :class:`ContactInputError` naming ``name`` and ``where``."""
    value = float(value)
    if not math.isfinite(value) or value <= 0.0:
        raise ContactInputError(f"{where}: {name} must be a positive finite number, got {value!r}")
    return value


def require_finite(value: float, name: str, where: str) -> float:
    """Return ``float(value)`` or raise :class:`ContactInputError` if it is not finite."""
    value = float(value)
    if not math.isfinite(value):
        raise ContactInputError(f"{where}: {name} must be finite, got {value!r}")
    return value


def require_poisson(nu: float, where: str) -> float:
    """Poisson's ratio in [0, 0.5] (the range of Kalker's tables)."""
    nu = float(nu)
    if not (0.0 <= nu <= 0.5):
        raise ContactInputError(f"{where}: Poisson's ratio must lie in [0, 0.5], got {nu!r}")
    return nu
