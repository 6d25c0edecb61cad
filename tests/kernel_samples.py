"""Small seeded test systems for the kernel tests: two disks, regular hexagonal packings and
dense jittered random samples in a periodic cell."""

from __future__ import annotations

import numpy as np

from floedem import State

MEAN_D = 0.05  # docs/model.md section 7: mean diameter <d> (m)
SQRT3 = np.sqrt(3.0)


def diameters(n: int, rng: np.random.Generator, mean_d: float = MEAN_D) -> np.ndarray:
    """Eq. (9), docs/model.md section 2: d = <d> sqrt(1.5 - R), R uniform in [0, 1)."""
    return mean_d * np.sqrt(1.5 - rng.random(n))


def hexagonal(nx: int, ny: int, a: float, d: float) -> State:
    """A regular triangular (hexagonal) packing of equal disks of diameter d at spacing a,
    nx disks per row, ny rows (ny even, so the cell holds a whole number of periods)."""
    assert ny % 2 == 0
    h = a * SQRT3 / 2.0
    col, row = np.meshgrid(np.arange(nx), np.arange(ny))
    x = np.stack([(col + 0.5 * (row % 2)).ravel() * a, row.ravel() * h], axis=1)
    return State.from_disks(x, np.full(nx * ny, 0.5 * d), [nx * a, ny * h])


def dense(nx: int, ny: int, seed: int, spacing: float = 0.95, jitter: float = 0.2,
          speed: float = 0.05, spin: float = 2.0, stretch: float = 1.0) -> State:
    """A dense polydisperse sample: a jittered triangular lattice of nx * ny sites at spacing
    ``spacing`` <d> (stretched by ``stretch`` along x), eq. (9) diameters, random peculiar
    velocities of zero total momentum and random spins."""
    rng = np.random.default_rng(seed)
    a = spacing * MEAN_D
    ax, ay = a * stretch, a * SQRT3 / 2.0
    col, row = np.meshgrid(np.arange(nx), np.arange(ny))
    x = np.stack([(col + 0.5 * (row % 2)).ravel() * ax, row.ravel() * ay], axis=1)
    x += rng.uniform(-jitter, jitter, x.shape) * a
    cell = np.array([nx * ax, ny * ay])
    x -= cell * np.floor(x / cell)
    n = nx * ny
    s = State.from_disks(x, 0.5 * diameters(n, rng), cell)
    v = rng.normal(0.0, speed, (n, 2))
    v -= np.sum(s.mass[:, None] * v, axis=0) / np.sum(s.mass)  # zero peculiar momentum
    s.v = v
    s.omega = rng.normal(0.0, spin, n)
    return s


def uniform(n: int, cell, seed: int, area_fraction: float = 0.9) -> State:
    """Disks at uniformly random positions (deep overlaps allowed): for neighbour searches."""
    rng = np.random.default_rng(seed)
    cell = np.asarray(cell, dtype=float)
    d = diameters(n, rng)
    d *= np.sqrt(area_fraction * cell[0] * cell[1] / np.sum(np.pi * d**2 / 4.0))
    x = rng.random((n, 2)) * cell
    return State.from_disks(x, 0.5 * d, cell)


def two_disks(sep, angle: float = 0.0, r=(0.025, 0.025), cell=(0.5, 0.5),
              heavy: float = 1.0, centre=None) -> State:
    """Two disks at centre distance ``sep``, the second along direction ``angle`` from the
    first, around ``centre`` (default mid-cell; positions are wrapped into the cell). ``heavy``
    scales the masses and moments of inertia (to keep velocities nearly constant)."""
    cell = np.asarray(cell, dtype=float)
    c = 0.5 * cell if centre is None else np.asarray(centre, dtype=float)
    n = np.array([np.cos(angle), np.sin(angle)])
    x = np.stack([c - 0.5 * sep * n, c + 0.5 * sep * n])
    x -= cell * np.floor(x / cell)
    s = State.from_disks(x, np.array(r, dtype=float), cell)
    s.mass = s.mass * heavy
    s.inertia = s.inertia * heavy
    return s
