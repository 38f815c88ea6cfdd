"""Length units. Millimetres inside; other units only at the edges."""

from __future__ import annotations

MM = 1.0
CM = 10.0
M = 1000.0
IN = 25.4

FACTORS = {"mm": MM, "cm": CM, "m": M, "in": IN}


def factor(unit: str) -> float:
    """Millimetres per one ``unit``; raises KeyError for unknown names."""
    return FACTORS[unit]


def to_mm(value, unit: str):
    """Convert a number or numpy array given in ``unit`` to millimetres."""
    return value * FACTORS[unit]


def from_mm(value, unit: str):
    """Convert a number or numpy array in millimetres to ``unit``."""
    return value / FACTORS[unit]
