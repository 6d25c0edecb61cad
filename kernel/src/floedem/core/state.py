"""The state of the disks: positions, velocities, sizes, the cell and the contact history,
and its validation before it reaches the kernel."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Optional

import numpy as np

from .constants import CONSTANTS
from .numbers import WHOLE_TOLERANCE, check_finite_positive, is_finite


@dataclass
class State:
    """Disks, cell and contact history; arrays are float64 unless noted.

    ``x`` (N, 2) positions in m, ``v`` (N, 2) peculiar velocities at the half step in m/s,
    ``omega`` (N,) rad/s, ``radius``, ``mass``, ``inertia`` (N,), ``cell`` (2,) side lengths
    in m. The neighbour block (``pairs`` ... ``growth``) is None for a fresh sample and is
    filled by the kernel; it carries the tangential-force history and what the neighbour
    list needs to continue a run bitwise. ``fn`` (optional: zeros where absent) holds each
    pair's normal force at the last implicit step, the warm start of the implicit solver
    (explicit phases carry it unchanged).
    """

    x: np.ndarray
    v: np.ndarray
    omega: np.ndarray
    radius: np.ndarray
    mass: np.ndarray
    inertia: np.ndarray
    cell: np.ndarray
    time: float = 0.0
    pressure_prev: float = 0.0
    pairs: Optional[np.ndarray] = None   # (P, 2) int32, i < j, sorted
    shifts: Optional[np.ndarray] = None  # (P, 2) int32 periodic image of j
    ft: Optional[np.ndarray] = None      # (P,) tangential force history, N
    fstate: Optional[np.ndarray] = None  # (P,) int8: 0 no force, 1 creeping, 2 failing
    disp: Optional[np.ndarray] = None    # (N, 2) peculiar displacement since refresh, m
    growth: Optional[np.ndarray] = None  # (2,) growth of space since refresh
    fn: Optional[np.ndarray] = None      # (P,) normal force of the last implicit step, N

    NEIGHBOUR_FIELDS = ("pairs", "shifts", "ft", "fstate", "disp", "growth", "fn")
    OPTIONAL_FIELDS = ("fn",)  # of the neighbour block

    @classmethod
    def from_disks(cls, x, radius, cell, rho: float = CONSTANTS.rho, v=None, omega=None) -> "State":
        """Disks of unit thickness: m = rho pi r^2, I = m r^2 / 2 (docs/model.md section 1)."""
        x = np.array(x, dtype=float)
        radius = np.array(radius, dtype=float)
        n = radius.shape[0] if radius.ndim == 1 else -1
        check_finite_positive("rho", rho)
        mass = rho * np.pi * radius**2
        return cls(
            x=x,
            v=np.zeros((n, 2)) if v is None else np.array(v, dtype=float),
            omega=np.zeros(n) if omega is None else np.array(omega, dtype=float),
            radius=radius,
            mass=mass,
            inertia=0.5 * mass * radius**2,
            cell=np.array(cell, dtype=float),
        )

    @property
    def n(self) -> int:
        return int(self.radius.shape[0])

    @property
    def area_fraction(self) -> float:
        return float(np.pi * np.sum(self.radius**2) / (self.cell[0] * self.cell[1]))

    def copy(self) -> "State":
        return dataclasses.replace(
            self, **{f.name: _copy(getattr(self, f.name)) for f in dataclasses.fields(self)}
        )

    def without_history(self) -> "State":
        """The same disks with the neighbour list and contact history dropped."""
        return dataclasses.replace(self.copy(), **{k: None for k in self.NEIGHBOUR_FIELDS})

    def to_kernel(self) -> dict:
        d = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        for k in self.NEIGHBOUR_FIELDS:
            if self.pairs is None or d[k] is None:
                d.pop(k)
        return d

    @classmethod
    def from_kernel(cls, d: dict) -> "State":
        return cls(**{f.name: d[f.name] for f in dataclasses.fields(cls)})


def _copy(a):
    return a.copy() if isinstance(a, np.ndarray) else a


def check_array(name, a, shape, dtype=float):
    if not isinstance(a, np.ndarray):
        raise ValueError(f"{name} must be a NumPy array, got {type(a).__name__}")
    if a.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got {a.shape}")
    if np.issubdtype(dtype, np.floating):
        if not (np.issubdtype(a.dtype, np.floating) or np.issubdtype(a.dtype, np.integer)):
            raise ValueError(f"{name} must hold real numbers, got dtype {a.dtype}")
        if not np.all(np.isfinite(a)):
            bad = np.argwhere(~np.isfinite(a))[0]
            raise ValueError(f"{name} must be finite, got {a[tuple(bad)]!r} at index {tuple(bad)}")
    else:
        if not np.issubdtype(a.dtype, np.integer):
            raise ValueError(f"{name} must hold integers, got dtype {a.dtype}")
        info = np.iinfo(dtype)
        if a.size and (a.min() < info.min or a.max() > info.max):
            bad = np.argwhere((a < info.min) | (a > info.max))[0]
            raise ValueError(f"{name} must fit {np.dtype(dtype).name}, got {a[tuple(bad)]!r} "
                             f"at index {tuple(bad)}")


def validate_state(state: State) -> None:
    if not isinstance(state, State):
        raise ValueError(f"state must be a floedem.State, got {type(state).__name__}")
    if not isinstance(state.radius, np.ndarray):
        raise ValueError(f"radius must be a NumPy array, got {type(state.radius).__name__}")
    n = state.n
    if state.radius.ndim != 1 or n == 0:
        raise ValueError(f"N (number of disks) must be positive, got radius shape {state.radius.shape}")
    if n >= 2**31:
        raise ValueError(f"N must be below 2**31, got {n}")
    check_array("radius", state.radius, (n,))
    for name in ("radius", "mass", "inertia"):
        a = getattr(state, name)
        check_array(name, a, (n,))
        if np.any(a <= 0):
            i = int(np.argmin(a))
            raise ValueError(f"{name} must be positive, got {a[i]!r} for disk {i}")
        if np.any(a < np.finfo(float).tiny):  # subnormal: eq. (10) would give no time step
            i = int(np.argmin(a))
            raise ValueError(f"{name} must not be subnormal (below {np.finfo(float).tiny:.3g}), "
                             f"got {a[i]!r} for disk {i}")
    check_array("x", state.x, (n, 2))
    check_array("v", state.v, (n, 2))
    check_array("omega", state.omega, (n,))
    check_array("cell", state.cell, (2,))
    if np.any(state.cell <= 0):
        raise ValueError(f"cell side lengths must be positive, got {state.cell.tolist()}")
    for name in ("time", "pressure_prev"):
        v = getattr(state, name)
        if not is_finite(v):
            raise ValueError(f"{name} must be a finite number, got {v!r}")
    # A fresh sample lies in the cell; a continued one may have drifted out since its last
    # neighbour refresh (positions are wrapped at refreshes only), never by a whole cell.
    lo, hi = (0.0, 1.0) if state.pairs is None else (-1.0, 2.0)
    rel = state.x / state.cell
    if np.any(rel < lo) or np.any(rel > hi):
        i = int(np.argwhere((rel < lo) | (rel > hi))[0][0])
        raise ValueError(
            f"disk {i} at x = {state.x[i].tolist()} lies outside the cell {state.cell.tolist()}"
        )
    if state.pairs is not None:
        p = state.pairs.shape[0] if state.pairs.ndim == 2 else -1
        missing = [k for k in State.NEIGHBOUR_FIELDS
                   if k not in State.OPTIONAL_FIELDS and getattr(state, k) is None]
        if missing:
            raise ValueError(f"neighbour block incomplete: {missing} missing")
        check_array("pairs", state.pairs, (p, 2), np.int32)
        check_array("shifts", state.shifts, (p, 2), np.int32)
        check_array("ft", state.ft, (p,))
        check_array("fstate", state.fstate, (p,), np.int8)
        check_array("disp", state.disp, (n, 2))
        check_array("growth", state.growth, (2,))
        if state.fn is not None:
            check_array("fn", state.fn, (p,))
            if np.any(state.fn < 0):
                k = int(np.argmin(state.fn))
                raise ValueError(f"fn must be non-negative, got {state.fn[k]!r} for pair {k}")
        if np.any((state.fstate < 0) | (state.fstate > 2)):
            k = int(np.argwhere((state.fstate < 0) | (state.fstate > 2))[0][0])
            raise ValueError(f"fstate must be 0, 1 or 2, got {state.fstate[k]!r} for pair {k}")
        if np.any(state.growth <= 0):
            raise ValueError(f"growth must be positive, got {state.growth.tolist()}")
        _check_pairs(state)


def _check_pairs(state: State) -> None:
    """The neighbour list as the kernel keeps it (Neighbours.cc): pairs i < j, sorted, unique,
    indices in [0, N); and the image shifts of its last refresh, when every disk was wrapped
    into the cell and each pair took its minimum image: each component -1, 0 or 1, and at the
    refresh positions (x - disp) / growth the pair within half a cell on each axis (a wrong
    image puts it at least half a cell away). Disks drift between refreshes, the shifts do not."""
    i, j = state.pairs[:, 0], state.pairs[:, 1]
    bad = (i < 0) | (j <= i) | (j >= state.n)
    if np.any(bad):
        k = int(np.argmax(bad))
        raise ValueError(f"pairs must satisfy 0 <= i < j < N = {state.n}, got "
                         f"{state.pairs[k].tolist()} for pair {k}")
    key = i.astype(np.int64) * state.n + j
    if np.any(np.diff(key) <= 0):
        k = int(np.argmax(np.diff(key) <= 0)) + 1
        raise ValueError(f"pairs must be sorted and unique, got {state.pairs[k].tolist()} after "
                         f"{state.pairs[k - 1].tolist()} for pair {k}")
    bad = np.abs(state.shifts) > 1
    if np.any(bad):
        k = int(np.argwhere(bad)[0][0])
        raise ValueError(f"shifts must be -1, 0 or 1 (one periodic image), got "
                         f"{state.shifts[k].tolist()} for pair {k}")
    cell = state.cell / state.growth
    ref = (state.x - state.disp) / state.growth
    sep = ref[j] - ref[i] + state.shifts * cell
    bad = np.abs(sep) > 0.5 * cell * (1 + WHOLE_TOLERANCE)
    if np.any(bad):
        k = int(np.argwhere(bad)[0][0])
        raise ValueError(f"shifts {state.shifts[k].tolist()} of pair {k} {state.pairs[k].tolist()} "
                         f"are not the minimum image at the last neighbour refresh")
