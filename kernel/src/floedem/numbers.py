"""What counts as a number: the one check behind every validator of parameters and config.

A real number is a Python or NumPy int or float, not a bool (``True`` is an int to Python,
never a parameter), a string, ``None`` or an array. It imports nothing from floedem, so that
the lowest layer (the kernel's Python face) can use it.
"""

from __future__ import annotations

import math

import numpy as np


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
