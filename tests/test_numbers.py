"""What counts as a number (floedem.core.numbers), the check behind every parameter validator."""

import math

import numpy as np
import pytest

from floedem.core.numbers import is_finite, is_integer, is_real

REAL = [1, -2, 1.5, np.float32(2.5), np.float64(0.1), np.int64(3), np.uint8(4), math.nan,
        math.inf, -math.inf, 10 ** 400]
NOT_REAL = [True, False, np.bool_(True), "1", None, np.array(1.0), [1.0], 1j]


@pytest.mark.parametrize("v", REAL)
def test_real(v):
    assert is_real(v)


@pytest.mark.parametrize("v", NOT_REAL)
def test_not_real(v):
    assert not is_real(v) and not is_finite(v) and not is_integer(v)


def test_finite():
    assert all(is_finite(v) for v in (1, -2, 1.5, np.float32(2.5), np.int64(3), 0.0))
    # NaN, infinities, and an int too large for a float (no OverflowError)
    assert not any(is_finite(v) for v in (math.nan, math.inf, -math.inf, np.float64("nan"),
                                          10 ** 400))


def test_integer():
    assert all(is_integer(v) for v in (0, -3, np.int64(3), np.uint8(4), 10 ** 400))
    assert not any(is_integer(v) for v in (1.0, np.float64(2.0), True, np.bool_(False)))
