"""What counts as a number, the one check behind every validator of parameters and config: a
real scalar, finite, an integer, positive, a whole number of parts.

A real number is a Python or NumPy int or float, not a bool (``True`` is an int to Python,
never a parameter), a string, ``None`` or an array. The bottom of the package: it imports
nothing of floedem."""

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
    """A real scalar: a Python or NumPy int or float, but not a bool."""
    return (isinstance(value, (int, float, np.integer, np.floating))
            and not isinstance(value, (bool, np.bool_)))


def is_finite(value) -> bool:
    """A finite real scalar (:func:`is_real`, neither NaN nor infinite); an int too large for
    a float is not finite."""
    if not is_real(value):
        return False
    try:
        return math.isfinite(value)
    except OverflowError:
        return False


def is_integer(value) -> bool:
    """A Python or NumPy int, but not a bool."""
    return isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))


def check_finite_positive(name, value, allow_zero=False):
    ok = is_finite(value) and (value >= 0 if allow_zero else value > 0)
    if not ok:
        need = "non-negative" if allow_zero else "positive"
        raise ValueError(f"{name} must be {need} and finite, got {value!r}")
