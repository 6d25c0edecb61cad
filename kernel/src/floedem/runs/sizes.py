"""Floe-size distributions of a sample's disks (docs/model.md, section 2): the paper's eq. (9),
the default, and two others observed floe sizes are described by, a truncated power law and a
truncated lognormal. Each is scaled so that its mean of d^2 is <d>^2 exactly, as eq. (9)'s is:
every distribution covers the same area per disk, so a sample of N disks fills the same cell.

- ``eq9``: d = <d> sqrt(1.5 - R), R uniform in [0, 1) (d_max / d_min = sqrt 3);
- ``power_law``: the number of disks of diameter d falls as d^-alpha between d_min and
  d_max = ``ratio`` d_min (density proportional to d^-alpha there);
- ``lognormal``: ln d normal with standard deviation ``sigma``, truncated to
  [d_min, d_max = ``ratio`` d_min] symmetrically about its median.

d_max / d_min is at most :data:`MAX_RATIO`: the explicit step scales with the smallest disk
(eq. 10 for its mass, proportional to d_min^2) and the neighbour bins with the largest, so a
wide range costs steps and pairs at once.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import special, stats

from ..core.numbers import is_finite

KINDS = ("eq9", "power_law", "lognormal")

# Largest d_max / d_min: at 10 the lightest disk has about 1/20 of the mass of the mean one
# (the explicit step about 1/4.5 of eq. 9's) and a neighbour bin of the largest disk holds
# about 100 of the smallest.
MAX_RATIO = 10.0


@dataclass(frozen=True)
class SizeDistribution:
    """A floe-size distribution: ``kind`` (:data:`KINDS`), with ``ratio`` (d_max / d_min) for
    the power law and the lognormal, ``alpha`` (the power law's exponent) and ``sigma`` (the
    lognormal's standard deviation of ln d)."""

    kind: str = "eq9"
    ratio: float = 5.0
    alpha: float = 2.5
    sigma: float = 0.5

    def validate(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"preparation.size_distribution must be one of {KINDS}, got "
                             f"{self.kind!r}")
        if self.kind == "eq9":
            return
        if not (is_finite(self.ratio) and 1 < self.ratio <= MAX_RATIO):
            raise ValueError(f"preparation.size_ratio (d_max / d_min) must lie in (1, "
                             f"{MAX_RATIO:g}], got {self.ratio!r}: the step scales with the "
                             f"smallest disk, the neighbour bins with the largest")
        if self.kind == "power_law" and not is_finite(self.alpha):
            raise ValueError(f"preparation.size_alpha must be a finite number, got "
                             f"{self.alpha!r}")
        if self.kind == "lognormal" and not (is_finite(self.sigma) and self.sigma > 0):
            raise ValueError(f"preparation.size_sigma must be positive and finite, got "
                             f"{self.sigma!r}")

    def keys(self) -> tuple:
        """The preparation fields (``size_<name>``) this distribution uses besides its kind:
        none for eq. (9), so a default sample's parameters are those of before."""
        return {"eq9": (), "power_law": ("ratio", "alpha"),
                "lognormal": ("ratio", "sigma")}[self.kind]

    def tag(self) -> str:
        """The distribution in a file name: ``eq9``, ``pl2.5r5`` (alpha, ratio),
        ``ln0.5r5`` (sigma, ratio)."""
        if self.kind == "eq9":
            return "eq9"
        if self.kind == "power_law":
            return f"pl{self.alpha:g}r{self.ratio:g}"
        return f"ln{self.sigma:g}r{self.ratio:g}"

    def quantile(self, u, mean_diameter: float) -> np.ndarray:
        """The diameters at the probabilities ``u`` (the inverse of the distribution
        function), mean d^2 = ``mean_diameter``^2."""
        u = np.asarray(u, float)
        if self.kind == "eq9":  # d^2 uniform on [<d>^2 / 2, 1.5 <d>^2]
            return mean_diameter * np.sqrt(0.5 + u)
        d_min, _ = self.bounds(mean_diameter)
        if self.kind == "power_law":  # the inverse of the integral of x^-alpha over [1, x]
            k, q = 1.0 - self.alpha, self.ratio
            if abs(k) < 1e-12:
                return d_min * q**u
            return d_min * (1.0 + u * (q**k - 1.0)) ** (1.0 / k)
        half = 0.5 * math.log(self.ratio) / self.sigma
        median = d_min * math.sqrt(self.ratio)
        return np.exp(stats.truncnorm.ppf(u, -half, half, loc=math.log(median), scale=self.sigma))

    def _moment2_over_dmin2(self) -> float:
        """E[d^2] / d_min^2 of the distribution with d_min = 1."""
        q = self.ratio
        if self.kind == "power_law":
            return _power_integral(2.0 - self.alpha, q) / _power_integral(-self.alpha, q)
        s, half = self.sigma, 0.5 * math.log(q) / self.sigma
        # ln d = ln sqrt(q) + s Z, Z standard normal truncated to [-half, half]:
        # E[exp(2 s Z)] = exp(2 s^2) (Phi(half - 2s) - Phi(-half - 2s)) / (Phi(half) - Phi(-half))
        mass = special.ndtr(half) - special.ndtr(-half)
        shifted = special.ndtr(half - 2 * s) - special.ndtr(-half - 2 * s)
        return q * math.exp(2 * s * s) * shifted / mass

    def bounds(self, mean_diameter: float) -> tuple:
        """(d_min, d_max) of the distribution."""
        if self.kind == "eq9":
            return mean_diameter / math.sqrt(2.0), mean_diameter * math.sqrt(1.5)
        d_min = mean_diameter / math.sqrt(self._moment2_over_dmin2())
        return d_min, self.ratio * d_min

    def draw(self, n: int, mean_diameter: float, rng: np.random.Generator) -> np.ndarray:
        """``n`` diameters drawn from ``rng``: eq. (9) exactly as it was drawn before the
        other distributions existed; the others by :meth:`quantile` of ``n`` uniform numbers."""
        if self.kind == "eq9":
            return mean_diameter * np.sqrt(1.5 - rng.random(n))
        return self.quantile(rng.random(n), mean_diameter)


def _power_integral(p: float, q: float) -> float:
    """The integral of x^p over [1, q]."""
    return math.log(q) if abs(p + 1.0) < 1e-12 else (q ** (p + 1.0) - 1.0) / (p + 1.0)
