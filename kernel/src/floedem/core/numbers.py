"""Checks of plain numbers, each written once: a real scalar (not a bool), finite, positive,
a whole number of parts. The bottom of the package: it imports nothing of floedem."""

from __future__ import annotations

import math

import numpy as np

# Relative tolerance of "a whole number of intervals": 0.1 / 0.02 is 5.000000000000001.
WHOLE_TOLERANCE = 1e-9


def whole_multiple(total: float, part: float) -> bool:
    """Whether ``total`` is a whole number (at least one) of ``part``, to within rounding."""
    n = total / part
    return (math.isfinite(n) and round(n) >= 1
            and abs(n - round(n)) <= WHOLE_TOLERANCE * max(1.0, n))


def is_real(value) -> bool:
    """A real scalar: Python or NumPy int or float, but not bool (nor a string)."""
    return (isinstance(value, (int, float, np.integer, np.floating))
            and not isinstance(value, (bool, np.bool_)))


def is_finite(value) -> bool:
    """math.isfinite, False (not an OverflowError) for an int too large for a float."""
    try:
        return math.isfinite(value)
    except OverflowError:  # an int too large for a float
        return False


def check_finite_positive(name, value, allow_zero=False):
    ok = is_real(value) and is_finite(value)
    ok = ok and (value >= 0 if allow_zero else value > 0)
    if not ok:
        need = "non-negative" if allow_zero else "positive"
        raise ValueError(f"{name} must be {need} and finite, got {value!r}")
