"""A slow, readable NumPy reference of the floedem model (docs/model.md, sections 1-6), for tests only.

Written from the paper's equations (docs/model.md), not from the C++: every pair of disks is examined at every step through
the minimum image (no cell grid, no neighbour list), so it also checks that the kernel's list
never misses a contact. Meant for tens of disks and hundreds of steps.

Conventions (docs/model.md, sections 3-5):
- n is the unit normal from disk i to disk j (i < j), t = (-n_y, n_x).
- eps_s = diag(-ex, -ey); U = v_j - v_i + eps_s . (x_j - x_i); separating speed un = U . n.
- viscous-plastic: Fn = clamp(-kv un, 0, P*); elastic: Fn = max(0, kn overlap - cn un).
- tangential: Ut = U . t - w_i r_i - w_j r_j (disk i's surface at the contact moves with
  w_i r_i t, disk j's with -w_j r_j t); Ft = clamp(Ft_old - ks dt Ut, -mu Fn, mu Fn).
- force on j: Fn n + Ft t, on i the opposite; torque on each disk p: -r_p Ft.
- a contact is a pair whose centres are closer than r_i + r_j; when it opens its Ft is dropped.
- the implicit scheme (``implicit_step``): the normal forces F solve the box-constrained
  problem 0 <= F <= P* for w = A F + q, A = J M^-1 J^T + I / (kv dt), q = un* / dt, with J the
  normal rows (un = J v + space part), un* the separating speed at v* = v + dt M^-1 (tangential
  spring capped against the warm-start normal force); F = 0 needs w >= 0, F = P* needs w <= 0,
  else w = 0. The step's tangential force is the spring capped against F.
- the census at an interval end (``census``): the overlapping pairs of the state then, those
  whose normal force under the law (before the no-tension cut) is not positive at that state
  with the next step's rate of space, their mean overlap over the mean diameter, and the void
  area cell - sum pi r^2 + sum of the pairwise lens areas (textbook formula, ``lens_area``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


def oscillator_dt(k: float, c: float, m: float) -> float:
    """Eq. (10), docs/model.md section 6: dt < (2 / w) (sqrt(1 + z^2) - z), w = sqrt(k/m), z = c / (2 sqrt(k m))."""
    w = math.sqrt(k / m)
    z = c / (2.0 * math.sqrt(k * m))
    return (2.0 / w) * (math.sqrt(1.0 + z * z) - z)


@dataclass
class Law:
    """The parameters of one phase, in SI units (docs/model.md, sections 3-4)."""

    law: str = "viscous_plastic"  # or "elastic"
    ex: float = 0.0
    ey: float = 0.0
    kv: float = 100.0
    ks: float = 2.5e5
    pstar: float = 0.00625
    mu: float = 0.5
    kn: float = 0.0
    cn: float = 0.0
    dt: float = 1e-5
    servo_pressure: float = 0.0  # > 0: isotropic rate scaled by clamp(1 - p_prev / target)
    drag: float = 0.0  # preparation only: background drag on peculiar motion (1/s)
    # readings of the model the paper leaves open (floedem.core.Model): no rotation (spins
    # held at zero), eq. (7) against the previous step's normal force (the phase's first step
    # against its own), U_t without the strain rate of space
    rotation: bool = True
    coulomb_cap: str = "current"
    tangential_space: bool = True


class Reference:
    """Disks in a deforming periodic cell, advanced one leapfrog step at a time (eq. 1-2)."""

    def __init__(self, x, v, omega, radius, mass, inertia, cell, pressure_prev=0.0,
                 history=None):
        self.x = np.array(x, dtype=float)
        self.v = np.array(v, dtype=float)
        self.w = np.array(omega, dtype=float)
        self.r = np.array(radius, dtype=float)
        self.m = np.array(mass, dtype=float)
        self.inertia = np.array(inertia, dtype=float)
        self.cell = np.array(cell, dtype=float)
        self.pressure_prev = float(pressure_prev)
        n = len(self.r)
        self.i, self.j = np.triu_indices(n, 1)  # every pair once, i < j, sorted by (i, j)
        self.index = {(int(a), int(b)): k for k, (a, b) in enumerate(zip(self.i, self.j))}
        self.ft = np.zeros(len(self.i))  # tangential force history on j along t
        self.force_state = np.zeros(len(self.i), dtype=int)  # 0 none, 1 creeping, 2 failing
        self.fn_prev = None  # the last step's normal force per pair; None: a phase's first step
        if history is not None:  # {(i, j): (ft, force_state)}
            for pair, (f, s) in history.items():
                self.ft[self.index[pair]] = f
                self.force_state[self.index[pair]] = s
        self.time = 0.0

    @classmethod
    def from_state(cls, state) -> "Reference":
        """From a floedem.State (its contact history included, if it has one)."""
        history = None
        if state.pairs is not None:
            history = {(int(a), int(b)): (float(f), int(s))
                       for (a, b), f, s in zip(state.pairs, state.ft, state.fstate)}
        ref = cls(state.x, state.v, state.omega, state.radius, state.mass, state.inertia,
                  state.cell, state.pressure_prev, history)
        ref.time = state.time
        return ref

    # --- one step -----------------------------------------------------------------------

    def contacts(self, law: Law, ex: float, ey: float) -> dict:
        """Forces of every touching pair at the current positions (eq. 3-7)."""
        i, j, r = self.i, self.j, self.r
        sep = self.x[j] - self.x[i]
        sep -= self.cell * np.round(sep / self.cell)  # minimum image
        dist = np.sqrt(np.sum(sep**2, axis=1))
        reach = r[i] + r[j]
        touching = dist < reach
        k = np.flatnonzero(touching)
        i, j, sep, dist, reach = i[k], j[k], sep[k], dist[k], reach[k]

        n = sep / dist[:, None]
        t = np.stack([-n[:, 1], n[:, 0]], axis=1)
        # eq. (3): relative velocity of j with respect to i, with the deformation of space
        u = self.v[j] - self.v[i] + np.array([-ex, -ey]) * sep
        un = np.sum(u * n, axis=1)  # > 0: separating

        if law.law == "viscous_plastic":  # eq. (4)-(5)
            viscous = -law.kv * un
            fn = np.clip(viscous, 0.0, law.pstar)
            state = np.where(viscous <= 0.0, 0, np.where(viscous >= law.pstar, 2, 1))
        else:  # preparation: linear elastic, optional normal damping, no tension
            fn = np.maximum(0.0, law.kn * (reach - dist) - law.cn * un)
            state = np.where(fn > 0.0, 1, 0)

        # eq. (6)-(7): incremental spring, Coulomb cap
        u_t = u if law.tangential_space else self.v[j] - self.v[i]
        ut = np.sum(u_t * t, axis=1) - self.w[i] * r[i] - self.w[j] * r[j]
        previous = law.coulomb_cap == "previous" and self.fn_prev is not None
        cap = law.mu * (self.fn_prev[k] if previous else fn)
        ft_trial = self.ft[k] - law.ks * law.dt * ut  # before the Coulomb cap
        ft = np.clip(ft_trial, -cap, cap)

        prev = self.force_state[k]
        chatter = ((prev == 0) & (state == 2)) | ((prev == 2) & (state == 0))
        return dict(k=k, i=i, j=j, n=n, t=t, fn=fn, ft=ft, state=state, dist=dist,
                    reach=reach, chatter=chatter, xi=self.x[i], cell=self.cell.copy(),
                    sep=sep, un=un, ft_trial=ft_trial, rate=(ex, ey))

    def rate(self, law: Law) -> tuple[float, float]:
        """The strain rate of space for the next step (the servo scales it while preparing)."""
        ex, ey = law.ex, law.ey
        if law.servo_pressure > 0.0:
            g = min(1.0, max(-1.0, 1.0 - self.pressure_prev / law.servo_pressure))
            ex, ey = ex * g, ey * g
        return ex, ey

    def step(self, law: Law) -> dict:
        """One step: forces at x^n from v^{n-1/2}, then eq. (2) and eq. (1). Returns the
        instantaneous stress (normal and tangential parts) and the contact counts."""
        ex, ey = self.rate(law)
        if not law.rotation:
            self.w = np.zeros_like(self.w)
        c = self.contacts(law, ex, ey)
        i, j, n, t, fn, ft = c["i"], c["j"], c["n"], c["t"], c["fn"], c["ft"]
        self.fn_prev = np.zeros(len(self.i))
        self.fn_prev[c["k"]] = fn

        # contact history: kept for touching pairs, dropped for every other pair
        self.ft[:] = 0.0
        self.force_state[:] = 0
        self.ft[c["k"]] = ft
        self.force_state[c["k"]] = c["state"]

        f_on_j = fn[:, None] * n + ft[:, None] * t
        force = np.zeros_like(self.x)
        np.add.at(force, j, f_on_j)
        np.add.at(force, i, -f_on_j)
        torque = np.zeros_like(self.w)
        np.add.at(torque, i, -self.r[i] * ft)
        np.add.at(torque, j, -self.r[j] * ft)

        # eq. (8): disk i contributes r_i n F (F the force it exerts on j, n from i to the
        # contact); disk j contributes r_j (-n)(-F). Together (r_i + r_j) n_a F_b per contact.
        area = self.cell[0] * self.cell[1]
        w = c["reach"] / area
        sigma_n = np.einsum("k,ka,kb->ab", w * fn, n, n)
        sigma_t = np.einsum("k,ka,kb->ab", w * ft, n, t)
        self.pressure_prev = 0.5 * np.trace(sigma_n + sigma_t)

        # eq. (2) then eq. (1); the preparation's drag acts on the old peculiar velocity
        v_old, w_old = self.v, self.w
        self.v = v_old + force * (law.dt / self.m[:, None])
        self.w = w_old + torque * (law.dt / self.inertia) if law.rotation else w_old
        if law.drag > 0.0:
            self.v = self.v - (law.drag * law.dt) * v_old
            self.w = self.w - (law.drag * law.dt) * w_old
        rate = law.dt * np.array([ex, ey])
        self.x = self.x + law.dt * self.v - rate * self.x
        self.cell = self.cell - rate * self.cell
        self.time += law.dt
        return dict(
            sigma_n=sigma_n, sigma_t=sigma_t, contacts=len(fn),
            failing=int(np.sum(c["state"] == 2)), chatter=int(np.sum(c["chatter"])),
            record=c,
        )

    def implicit_problem(self, law: Law, fn_warm: dict) -> dict:
        """The implicit step's box-constrained problem at the current state (see the module
        docstring). ``fn_warm``: {(i, j): normal force of the last step}, the warm start whose
        Coulomb cap the tangential force of v* uses. Returns the contacts (``c``, as
        :meth:`contacts`), A, q, the uncapped spring ``ft_trial`` and the rates."""
        ex, ey = self.rate(law)
        c = self.contacts(law, ex, ey)
        i, j, n, t, r = c["i"], c["j"], c["n"], c["t"], self.r
        space_rate = np.array([-ex, -ey])  # eps_s = diag(-ex, -ey)
        d = self._sep(i, j)
        u = self.v[j] - self.v[i] + space_rate * d
        ut = np.sum(u * t, axis=1) - self.w[i] * r[i] - self.w[j] * r[j]
        ft_trial = self.ft[c["k"]] - law.ks * law.dt * ut
        warm = np.array([min(law.pstar, max(0.0, fn_warm.get((int(a), int(b)), 0.0)))
                         for a, b in zip(i, j)])
        ft_lag = np.clip(ft_trial, -law.mu * warm, law.mu * warm)
        m = len(i)
        nd = len(self.r)
        # generalized velocities (vx, vy) per disk; J_n: un = (v_j - v_i) . n (+ space part)
        jn = np.zeros((m, 2 * nd))
        rows = np.arange(m)
        jn[rows, 2 * j], jn[rows, 2 * j + 1] = n[:, 0], n[:, 1]
        jn[rows, 2 * i], jn[rows, 2 * i + 1] = -n[:, 0], -n[:, 1]
        minv = np.repeat(1.0 / self.m, 2)
        f_t = np.zeros(2 * nd)
        f_on_j = ft_lag[:, None] * t
        np.add.at(f_t, 2 * j, f_on_j[:, 0])
        np.add.at(f_t, 2 * j + 1, f_on_j[:, 1])
        np.add.at(f_t, 2 * i, -f_on_j[:, 0])
        np.add.at(f_t, 2 * i + 1, -f_on_j[:, 1])
        v_star = self.v.reshape(-1) + law.dt * minv * f_t
        space = np.sum((space_rate * d) * n, axis=1)
        un_star = jn @ v_star + space
        a = (jn * minv) @ jn.T + np.eye(m) / (law.kv * law.dt)
        return dict(c=c, A=a, q=un_star / law.dt, ft_trial=ft_trial, ex=ex, ey=ey)

    def tangent_problem(self, law: Law) -> dict:
        """The tangentially implicit step's problem at the current state (kernel/cpp/Implicit.h):
        with generalized velocities V = (vx, vy, w) per disk, J the normal rows (un = J_n V +
        space part) and the tangential ones (ut = J_t V + space part, the rotation in),
        u = u0 + dt W (F, T) with W = J M^-1 J^T; the law F = clamp(-kv un, 0, P*),
        T = clamp(T_old - ks dt ut, -mu F, mu F) at the new velocity. Returns the contacts
        ``c``, W (2m x 2m, normal rows first), u0 (2m), T_old and the rates."""
        ex, ey = self.rate(law)
        c = self.contacts(law, ex, ey)
        i, j, n, t, r = c["i"], c["j"], c["n"], c["t"], self.r
        m, nd = len(i), len(self.r)
        rows = np.arange(m)
        jac = np.zeros((2 * m, 3 * nd))
        for a, dirs in ((0, n), (1, t)):
            jac[a * m + rows, 3 * j], jac[a * m + rows, 3 * j + 1] = dirs[:, 0], dirs[:, 1]
            jac[a * m + rows, 3 * i], jac[a * m + rows, 3 * i + 1] = -dirs[:, 0], -dirs[:, 1]
        jac[m + rows, 3 * i + 2] = -r[i]
        jac[m + rows, 3 * j + 2] = -r[j]
        # without rotation the spins are held at zero: no rotational compliance
        spin = (1.0 / self.inertia) if law.rotation else np.zeros(nd)
        minv = np.stack([1.0 / self.m, 1.0 / self.m, spin], axis=1).reshape(-1)
        w = self.w if law.rotation else np.zeros(nd)
        vel = np.concatenate([self.v, w[:, None]], axis=1).reshape(-1)
        space = np.array([-ex, -ey]) * self._sep(i, j)
        space_t = np.sum(space * t, axis=1) if law.tangential_space else np.zeros(m)
        u0 = jac @ vel + np.concatenate([np.sum(space * n, axis=1), space_t])
        return dict(c=c, W=(jac * minv) @ jac.T, u0=u0, t_old=self.ft[c["k"]].copy(),
                    jac=jac, minv=minv, ex=ex, ey=ey)

    def _sep(self, i, j):
        sep = self.x[j] - self.x[i]
        return sep - self.cell * np.round(sep / self.cell)

    def implicit_step(self, law: Law, fn_warm: dict, solve=None) -> dict:
        """One implicit step (eq. 1-2 with the normal forces of :meth:`implicit_problem`),
        solved by ``solve(A, q, pstar) -> F`` (default :func:`box_lcp`). Returns what
        :meth:`step` returns, with ``F`` (per contact) and the problem."""
        prob = self.implicit_problem(law, fn_warm)
        c, ex, ey = prob["c"], prob["ex"], prob["ey"]
        f_n = (solve or box_lcp)(prob["A"], prob["q"], law.pstar)
        f_t = np.clip(prob["ft_trial"], -law.mu * f_n, law.mu * f_n)
        i, j, n, t = c["i"], c["j"], c["n"], c["t"]
        state = np.where(f_n <= 0.0, 0, np.where(f_n >= law.pstar, 2, 1))
        prev = self.force_state[c["k"]]
        chatter = ((prev == 0) & (state == 2)) | ((prev == 2) & (state == 0))
        self.ft[:] = 0.0
        self.force_state[:] = 0
        self.ft[c["k"]] = f_t
        self.force_state[c["k"]] = state
        f_on_j = f_n[:, None] * n + f_t[:, None] * t
        force = np.zeros_like(self.x)
        np.add.at(force, j, f_on_j)
        np.add.at(force, i, -f_on_j)
        torque = np.zeros_like(self.w)
        np.add.at(torque, i, -self.r[i] * f_t)
        np.add.at(torque, j, -self.r[j] * f_t)
        area = self.cell[0] * self.cell[1]
        w = c["reach"] / area
        sigma_n = np.einsum("k,ka,kb->ab", w * f_n, n, n)
        sigma_t = np.einsum("k,ka,kb->ab", w * f_t, n, t)
        self.pressure_prev = 0.5 * np.trace(sigma_n + sigma_t)
        self.v = self.v + force * (law.dt / self.m[:, None])
        self.w = self.w + torque * (law.dt / self.inertia)
        rate = law.dt * np.array([ex, ey])
        self.x = self.x + law.dt * self.v - rate * self.x
        self.cell = self.cell - rate * self.cell
        self.time += law.dt
        return dict(sigma_n=sigma_n, sigma_t=sigma_t, contacts=len(f_n),
                    failing=int(np.sum(state == 2)), chatter=int(np.sum(chatter)), F=f_n,
                    Ft=f_t, pairs=list(zip(i.tolist(), j.tolist())), problem=prob)

    # --- derived quantities -------------------------------------------------------------

    @property
    def kinetic_energy(self) -> float:
        return float(0.5 * np.sum(self.m * np.sum(self.v**2, axis=1))
                     + 0.5 * np.sum(self.inertia * self.w**2))

    @property
    def area_fraction(self) -> float:
        return float(np.pi * np.sum(self.r**2) / (self.cell[0] * self.cell[1]))

    def census(self, law: Law) -> dict:
        """The overlapping pairs of the current state (see the module docstring)."""
        ex, ey = self.rate(law)
        i, j, r = self.i, self.j, self.r
        sep = self.x[j] - self.x[i]
        sep -= self.cell * np.round(sep / self.cell)
        dist = np.sqrt(np.sum(sep**2, axis=1))
        reach = r[i] + r[j]
        k = np.flatnonzero(dist < reach)
        i, j, sep, dist, reach = i[k], j[k], sep[k], dist[k], reach[k]
        un = np.sum((self.v[j] - self.v[i] + np.array([-ex, -ey]) * sep) * sep, axis=1) / dist
        if law.law == "viscous_plastic":
            fn = -law.kv * un
        else:
            fn = law.kn * (reach - dist) - law.cn * un
        area = self.cell[0] * self.cell[1]
        open_area = area - np.pi * np.sum(r**2) + np.sum(lens_area(r[i], r[j], dist))
        return dict(
            overlaps=len(k), unloaded_overlaps=int(np.sum(fn <= 0.0)),
            overlap_mean=float(np.mean(reach - dist) / (2.0 * np.mean(r))) if len(k) else 0.0,
            open_area=float(open_area), open_area_fraction=float(open_area / area))

    def wrapped_x(self) -> np.ndarray:
        return self.x - self.cell * np.floor(self.x / self.cell)

    def run(self, law: Law, n_intervals: int, interval_steps: int) -> dict:
        """Per-interval means over every step, and end-of-interval values, as the kernel
        reports them."""
        keys = ("stress", "stress_normal", "stress_tangential", "contacts", "coordination",
                "failing_fraction", "chatter", "chatter_fraction", "kinetic_energy",
                "kinetic_energy_end", "speed_max_end", "cell", "area_fraction", "time")
        census_keys = ("overlaps", "unloaded_overlaps", "overlap_mean", "open_area",
                       "open_area_fraction")
        keys += census_keys
        out = {k: [] for k in keys}
        steps = []
        self.fn_prev = None  # a new phase
        for _ in range(n_intervals):
            sn = np.zeros((2, 2))
            st = np.zeros((2, 2))
            contacts = failing = chatter = 0
            ke = 0.0
            for _ in range(interval_steps):
                s = self.step(law)
                steps.append(s)
                sn += s["sigma_n"]
                st += s["sigma_t"]
                contacts += s["contacts"]
                failing += s["failing"]
                chatter += s["chatter"]
                ke += self.kinetic_energy
            m = interval_steps
            out["stress_normal"].append(sn / m)
            out["stress_tangential"].append(st / m)
            out["stress"].append((sn + st) / m)
            out["contacts"].append(contacts / m)
            out["coordination"].append(2.0 * contacts / m / len(self.r))
            out["failing_fraction"].append(failing / contacts if contacts else 0.0)
            out["chatter"].append(chatter / m)
            out["chatter_fraction"].append(chatter / contacts if contacts else 0.0)
            out["kinetic_energy"].append(ke / m)
            out["kinetic_energy_end"].append(self.kinetic_energy)
            out["speed_max_end"].append(float(np.max(np.sqrt(np.sum(self.v**2, axis=1)))))
            out["cell"].append(self.cell.copy())
            out["area_fraction"].append(self.area_fraction)
            out["time"].append(self.time)
            census = self.census(law)
            for k in census_keys:
                out[k].append(census[k])
        result = {k: np.array(v) for k, v in out.items()}
        result["steps"] = steps
        return result


def tangent_nsgs(prob: dict, law: Law, warm_f, warm_t, sweeps: int = 100000,
                 tol: float = 1e-15, cap_force=None) -> tuple:
    """Plain nonsmooth Gauss-Seidel (no colouring, no over-relaxation) on the assembled
    problem of :meth:`Reference.tangent_problem`: per contact, the normal force with the
    others held, then the tangential force capped against it (or, given ``cap_force``,
    against that fixed normal force per contact: the previous step's). Returns (F, T,
    sweeps)."""
    w, u0, m, dt = prob["W"], prob["u0"], len(prob["t_old"]), law.dt
    x = np.concatenate([np.clip(warm_f, 0.0, law.pstar), warm_t])
    x[m:] = np.clip(x[m:], -law.mu * x[:m], law.mu * x[:m])
    fixed = None if cap_force is None else np.clip(np.asarray(cap_force, float), 0.0, law.pstar)
    for sweep in range(1, sweeps + 1):
        change = 0.0
        for k in range(m):
            u = u0[k] + dt * (w[k] @ x)  # the normal row with contact k's own force in
            a = law.kv * dt * w[k, k]
            f = min(law.pstar, max(0.0, (a * x[k] - law.kv * u) / (1 + a)))
            change, x[k] = max(change, abs(f - x[k])), f
            kt = m + k
            ut = u0[kt] + dt * (w[kt] @ x)
            b = law.ks * dt * dt * w[kt, kt]
            g = (b * x[kt] + prob["t_old"][k] - law.ks * dt * ut) / (1 + b)
            cap = law.mu * (f if fixed is None else fixed[k])
            g = min(cap, max(-cap, g))
            change, x[kt] = max(change, abs(g - x[kt])), g
        if change <= tol * law.pstar:
            break
    return x[:m], x[m:], sweep


def tangent_lcp(prob: dict, law: Law) -> tuple:
    """The tangentially implicit step as a linear complementarity problem 0 <= z _|_ M z + q
    >= 0 (the 2-D Coulomb cap is polyhedral), in z = (F, T+, T-, lam, nu), T = T+ - T-:

        w_F   = A_nn F + A_nt T + q_n + nu    _|_ F
        w_T+  =  (A_tn F + A_tt T + q_t) + lam _|_ T+
        w_T-  = -(A_tn F + A_tt T + q_t) + lam _|_ T-
        w_lam = mu F - T+ - T-                 _|_ lam   (the cap)
        w_nu  = P* - F                         _|_ nu    (the plastic limit)

    with A = W + diag(I / (kv dt), I / (ks dt^2)), q_n = un0 / dt, q_t = ut0 / dt - T_old /
    (ks dt^2): the law of :meth:`Reference.tangent_problem` divided by dt (lam: the slip rate
    where the cap holds). Returns (M, q)."""
    w, u0, m, dt = prob["W"], prob["u0"], len(prob["t_old"]), law.dt
    a = w + np.diag(np.concatenate([np.full(m, 1.0 / (law.kv * dt)),
                                    np.full(m, 1.0 / (law.ks * dt * dt))]))
    q_n = u0[:m] / dt
    q_t = u0[m:] / dt - prob["t_old"] / (law.ks * dt * dt)
    ann, ant, atn, att = a[:m, :m], a[:m, m:], a[m:, :m], a[m:, m:]
    e, o = np.eye(m), np.zeros((m, m))
    mat = np.block([[ann, ant, -ant, o, e],
                    [atn, att, -att, e, o],
                    [-atn, -att, att, e, o],
                    [law.mu * e, -e, -e, o, o],
                    [-e, o, o, o, o]])
    q = np.concatenate([q_n, q_t, -q_t, np.zeros(m), np.full(m, law.pstar)])
    return mat, q


def box_lcp(a, q, upper):
    """The solution of 0 <= F <= upper for w = A F + q (A symmetric positive definite): the
    minimiser of F.A.F / 2 + q.F over the box, i.e. with A = L L^T the bounded least-squares
    problem |L^T F + L^-1 q| -> min, solved by the Bounded-Variable Least-Squares active-set
    method (finite, exact to round-off; nothing like Gauss-Seidel)."""
    from scipy.optimize import lsq_linear

    low = np.linalg.cholesky(a)
    sol = lsq_linear(low.T, -np.linalg.solve(low, q), bounds=(0.0, upper), method="bvls",
                     tol=1e-15, lsmr_tol=None)
    return np.clip(sol.x, 0.0, upper)


def lens_area(a, b, d):
    """Area where disks of radii a and b with centres d apart overlap (arrays): the textbook
    a^2 acos(ca) + b^2 acos(cb) - sqrt((-d+a+b)(d+a-b)(d-a+b)(d+a+b)) / 2, 0 apart, the smaller
    disk when one holds the other."""
    a, b, d = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (a, b, d)))
    out = np.zeros(a.shape)
    inside = d <= np.abs(a - b)
    out[inside] = np.pi * np.minimum(a, b)[inside] ** 2
    m = (d < a + b) & ~inside
    a, b, d = a[m], b[m], d[m]
    ca = np.clip((d**2 + a**2 - b**2) / (2.0 * d * a), -1.0, 1.0)
    cb = np.clip((d**2 + b**2 - a**2) / (2.0 * d * b), -1.0, 1.0)
    k = np.maximum(0.0, (-d + a + b) * (d + a - b) * (d - a + b) * (d + a + b))
    out[m] = a**2 * np.arccos(ca) + b**2 * np.arccos(cb) - 0.5 * np.sqrt(k)
    return out
