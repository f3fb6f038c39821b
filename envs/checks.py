"""Argument checks shared by the configuration dataclasses: real numbers, finite, positive.

Wrong types raise ``TypeError`` and wrong values ``ValueError``, each naming the argument, its
unit and what was expected (bools, strings and complex numbers are not real numbers here).
"""

from __future__ import annotations

import math
import numbers


def real(name: str, value, unit: str = "") -> float:
    """``value`` as a float; ``TypeError`` unless it is a real number."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be a real number{f' of {unit}' if unit else ''}, got {value!r}")
    return float(value)


def finite(name: str, value, unit: str = "") -> float:
    """``value`` as a finite float."""
    v = real(name, value, unit)
    if not math.isfinite(v):
        raise ValueError(f"{name} must be finite{f' [{unit}]' if unit else ''}, got {value!r}")
    return v


def positive(name: str, value, unit: str = "") -> float:
    """``value`` as a positive finite float."""
    v = real(name, value, unit)
    if not (math.isfinite(v) and v > 0):
        raise ValueError(f"{name} must be a positive finite number{f' of {unit}' if unit else ''}, got {value!r}")
    return v


def positive_int(name: str, value) -> int:
    """``value`` as a positive int (bools rejected)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise TypeError(f"{name} must be a positive integer, got {value!r}")
    if value < 1:
        raise ValueError(f"{name} must be a positive integer, got {value!r}")
    return int(value)
