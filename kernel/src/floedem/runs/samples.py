"""Sample preparation (docs/model.md section 8, step 1): loose fill, elastic isotropic compaction to the
densest state, viscous-plastic relaxation to rest. Each stage is a pure function of its input
state and parameters, and each is stored in its own netCDF file.

Friction: the paper compacts with "a linear elastic normal contact force" alone, so by default
(``compaction_mu = 0``) the compaction has no tangential force and depends on the seed only:
every friction value relaxes from the same compacted sample, and the sample's own ``mu``
enters with the viscous-plastic relaxation. ``compaction_mu = None`` (compacting with the
sample's own friction) and any positive value are departures from the paper, kept to measure
their effect.

Densest state (the stop criterion): the cell converges isotropically under a pressure servo
(the strain rate falls as the mean pressure nears its target, and reverses past it). The
densest state is reached, and the compaction stops, at the end of the first interval whose
mean pressure lies within ``stop_tolerance`` of ``stop_pressure * kn`` while the contact network
is connected (coordination >= ``stop_coordination``) and quasi-static (every disk slower than
``stop_speed``). Since p ~ z kn delta phi / (pi d), the target
``stop_pressure`` is close to the mean overlap over diameter that the sample will have.

Rest (the relaxation criterion): the first interval at zero strain rate, with the
viscous-plastic force on, whose end has every disk slower than ``rest_speed``.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import time as _time
from dataclasses import dataclass
from typing import Callable, Optional

import numpy as np

from ..data import io
from ..data.io import STAGES
from ..core import CONSTANTS, Phase, State, Stop, run_phase
from ..core.numbers import is_finite, is_integer
from .sizes import SizeDistribution

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class Preparation:
    """Every choice of the preparation (docs/model.md section 8: the paper leaves them open).

    ``compaction_mu``: the friction of the compaction. 0 (default) is the paper's elastic
    normal force alone (no tangential force); ``None`` compacts each sample with its own
    friction and a positive number with that friction, both departures from the paper.
    """

    n_disks: int = 1000
    mean_diameter: float = CONSTANTS.mean_diameter  # m
    rho: float = CONSTANTS.rho       # kg m-2 (unit thickness)
    ks: float = CONSTANTS.ks         # N/m, tangential spring
    pstar: float = CONSTANTS.pstar   # N, plastic limit, relaxation
    kv: float = Phase.kv             # N s/m, relaxation
    fill_area_fraction: float = 0.4  # loose fill
    aspect_ratio: float = 1.0        # Ly / Lx
    fill_speed: float = 0.01         # m/s, rms random speed per component
    kn: float = 2.5e5                # N/m, elastic normal stiffness (compaction only)
    damping_ratio: float = 0.3       # normal damping cn = 2 zeta sqrt(kn m_mean / 2)
    compaction_rate: float = 1.0     # 1/s, isotropic, before the servo slows it
    compaction_mu: Optional[float] = 0.0   # friction while compacting: 0, the paper's normal
    #                                        force alone; None: the sample's own mu (departure)
    drag: float = 20.0               # 1/s, background drag on peculiar motion (rattlers)
    stop_pressure: float = 0.03      # target pressure in units of kn (~ mean overlap / d)
    stop_tolerance: float = 0.02     # relative band around the target pressure
    stop_coordination: float = 3.0   # connected network
    stop_speed: float = 1e-4         # m/s, peak disk speed at the densest state
    compaction_interval: float = 0.005  # s
    compaction_max_time: float = 5.0    # s: no densest state by then is an error
    relax_interval: float = 0.005       # s
    relax_max_time: float = 1.0         # s
    rest_speed: float = 1e-5            # m/s
    safety_factor: float = 0.2
    margin: float = Phase.margin
    # the floe-size distribution (floedem.runs.sizes): eq. (9) unless given; the ratio
    # d_max / d_min, the power law's exponent and the lognormal's sigma apply to their kinds
    size_distribution: str = "eq9"
    size_ratio: float = 5.0
    size_alpha: float = 2.5
    size_sigma: float = 0.5

    @property
    def sizes(self) -> SizeDistribution:
        return SizeDistribution(self.size_distribution, self.size_ratio, self.size_alpha,
                                self.size_sigma)

    def size_keys(self) -> tuple:
        """The size fields of this preparation's distribution: none for eq. (9) (so that a
        default sample's parameters and attributes are those of before)."""
        kind = self.sizes
        return () if kind.kind == "eq9" else ("size_distribution",
                                              *(f"size_{k}" for k in kind.keys()))

    @classmethod
    def from_config(cls, cfg: dict) -> "Preparation":
        known = {f.name: f for f in dataclasses.fields(cls)}
        for key in cfg:
            if key not in known:
                raise ValueError(f"preparation: unknown key {key!r} (known: {sorted(known)})")
        p = cls(**cfg)
        p.validate()
        return p

    def validate(self) -> None:
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if f.name == "compaction_mu":
                if v is not None and not (is_finite(v) and v >= 0):
                    raise ValueError(f"preparation.compaction_mu must be null or a non-negative number, got {v!r}")
                continue
            if f.name.startswith("size_"):
                continue
            if f.name == "n_disks":
                if not is_integer(v) or v < 2:
                    raise ValueError(f"preparation.n_disks must be an integer >= 2, got {v!r}")
                continue
            if not is_finite(v) or v <= 0:
                raise ValueError(f"preparation.{f.name} must be positive and finite, got {v!r}")
        if not self.fill_area_fraction < 0.55:
            raise ValueError(
                "preparation.fill_area_fraction must be below 0.55 (random sequential "
                f"addition jams near 0.547), got {self.fill_area_fraction!r}")
        if not self.stop_tolerance < 1:
            raise ValueError(f"preparation.stop_tolerance must be below 1, got {self.stop_tolerance!r}")
        self.sizes.validate()

    def doubled(self) -> "Preparation":
        """The size check's sample: twice N at the same fill density, so twice the area."""
        return dataclasses.replace(self, n_disks=2 * self.n_disks)


def draw_diameters(n: int, mean_diameter: float, rng: np.random.Generator) -> np.ndarray:
    """Eq. (9): d = <d> sqrt(1.5 - R), R uniform in [0, 1) (the default
    :class:`~floedem.runs.sizes.SizeDistribution`)."""
    return SizeDistribution().draw(n, mean_diameter, rng)


def fill(prep: Preparation, seed: int) -> State:
    """Loose random sample: random sequential addition without overlaps (largest disks first),
    numbered in space (:func:`spatial_order`), random velocities of zero total momentum, all
    drawn from ``seed``."""
    rng = np.random.default_rng([seed, prep.n_disks])
    d = np.sort(prep.sizes.draw(prep.n_disks, prep.mean_diameter, rng))[::-1]
    r = 0.5 * d
    area = np.pi * np.sum(r**2) / prep.fill_area_fraction
    lx = math.sqrt(area / prep.aspect_ratio)
    cell = np.array([lx, prep.aspect_ratio * lx])
    x = _place_without_overlaps(r, cell, rng)
    order = spatial_order(x, cell, 2.0 * prep.mean_diameter)
    state = State.from_disks(x[order], r[order], cell, rho=prep.rho)
    v = rng.normal(0.0, prep.fill_speed, size=(prep.n_disks, 2))
    v -= np.sum(state.mass[:, None] * v, axis=0) / np.sum(state.mass)
    state.v = v
    return state


def spatial_order(x: np.ndarray, cell: np.ndarray, size: float) -> np.ndarray:
    """Disk numbering along rows of square bins of side ``size``, alternating direction
    (boustrophedon): neighbours in space get nearby numbers, so the kernel's per-disk arrays
    are read from cache (measured with ``python -m floedem.bench.kernel --spatial-order``). Only
    the labels change, not the sample."""
    nb = np.maximum((cell // size).astype(int), 1)
    bx = np.minimum((x[:, 0] / cell[0] * nb[0]).astype(int), nb[0] - 1)
    by = np.minimum((x[:, 1] / cell[1] * nb[1]).astype(int), nb[1] - 1)
    bx = np.where(by % 2 == 1, nb[0] - 1 - bx, bx)
    return np.lexsort((x[:, 0], bx, by))


def _place_without_overlaps(r, cell, rng, max_tries=100000):
    """Random sequential addition on a bin grid (minimum image)."""
    n = r.shape[0]
    bin_size = 2 * r.max()
    nb = np.maximum((cell // bin_size).astype(int), 1)
    bins: dict[tuple[int, int], list[int]] = {}
    x = np.empty((n, 2))
    for k in range(n):
        for _ in range(max_tries):
            p = rng.random(2) * cell
            b = (int(p[0] / cell[0] * nb[0]) % nb[0], int(p[1] / cell[1] * nb[1]) % nb[1])
            near = [j for dx in (-1, 0, 1) for dy in (-1, 0, 1)
                    for j in bins.get(((b[0] + dx) % nb[0], (b[1] + dy) % nb[1]), ())]
            if near:
                s = x[near] - p
                s -= cell * np.round(s / cell)
                if np.any(np.einsum("ij,ij->i", s, s) < (r[near] + r[k]) ** 2):
                    continue
            x[k] = p
            bins.setdefault(b, []).append(k)
            break
        else:
            raise RuntimeError(f"could not place disk {k} without overlap: lower fill_area_fraction")
    return x


def contact_summary(state: State) -> dict:
    """Geometric contacts (overlapping pairs) of a state with a neighbour list."""
    i, j = state.pairs[:, 0], state.pairs[:, 1]
    s = state.x[j] - state.x[i] + state.shifts * state.cell
    dist = np.hypot(s[:, 0], s[:, 1])
    reach = state.radius[i] + state.radius[j]
    touching = dist < reach
    overlap = (reach - dist)[touching] / (2.0 * np.mean(state.radius))
    n = state.n
    per_disk = np.bincount(i[touching], minlength=n) + np.bincount(j[touching], minlength=n)
    rattler = per_disk < 2
    ii, jj = i[touching], j[touching]
    backbone = ~rattler[ii] & ~rattler[jj]
    n_bb = int(np.sum(~rattler))
    return dict(
        contacts=int(np.sum(touching)),
        coordination=2.0 * np.sum(touching) / n,
        n_rattlers=int(np.sum(rattler)),
        coordination_no_rattlers=(2.0 * np.sum(backbone) / n_bb) if n_bb else 0.0,
        overlap_mean=float(np.mean(overlap)) if overlap.size else 0.0,
        overlap_max=float(np.max(overlap)) if overlap.size else 0.0,
        area_fraction=state.area_fraction,
    )


def normal_damping(prep: Preparation, state: State) -> float:
    """The compaction's normal dashpot cn = 2 zeta sqrt(kn <m> / 2) (N s/m)."""
    return 2.0 * prep.damping_ratio * math.sqrt(prep.kn * float(np.mean(state.mass)) / 2.0)


def compaction_friction(prep: Preparation, mu: Optional[float]) -> float:
    """The friction the compaction uses: ``prep.compaction_mu``, or the sample's own ``mu``
    where that is None."""
    if prep.compaction_mu is not None:
        return float(prep.compaction_mu)
    if mu is None:
        raise ValueError("preparation.compaction_mu is null (compact with the sample's own "
                         "friction), so the compaction needs the sample's mu")
    return float(mu)


def compaction_phase(state: State, prep: Preparation, mu: Optional[float] = None) -> Phase:
    """The kernel phase of :func:`compact` from the fill ``state``."""
    p_target = prep.stop_pressure * prep.kn
    n_int = max(1, round(prep.compaction_max_time / prep.compaction_interval))
    return Phase(
        law="elastic", duration=n_int * prep.compaction_interval,
        interval=prep.compaction_interval,
        strain_rate=(prep.compaction_rate, prep.compaction_rate),
        mu=compaction_friction(prep, mu), ks=prep.ks,
        kn=prep.kn, cn=normal_damping(prep, state), safety_factor=prep.safety_factor,
        margin=prep.margin, servo_pressure=p_target, drag=prep.drag,
        stop=Stop(pressure_min=(1 - prep.stop_tolerance) * p_target,
                  pressure_max=(1 + prep.stop_tolerance) * p_target,
                  coordination_min=prep.stop_coordination, speed_max=prep.stop_speed),
    )


def compact(state: State, prep: Preparation, mu: Optional[float] = None,
            progress: Optional[Callable[[dict], None]] = None,
            threads: int = 1) -> tuple[State, dict]:
    """Elastic isotropic compaction under the pressure servo to the densest state, with the
    friction :func:`compaction_friction` (none by default: the sample's ``mu`` is used only
    when ``prep.compaction_mu`` is None). With friction 0 the kernel skips the tangential
    spring, so no tangential force or spin builds up. A time step too long for the elastic
    contacts raises :class:`~floedem.InstabilityError` (the kernel's energy balance)."""
    phase = dataclasses.replace(compaction_phase(state, prep, mu), threads=threads)
    p_target = phase.servo_pressure
    out, res = run_phase(state, phase, progress)
    iv = res.intervals
    if res.status != "stopped":
        p_last = 0.5 * (iv["stress"][-1, 0, 0] + iv["stress"][-1, 1, 1])
        raise RuntimeError(
            f"compaction did not reach the densest state within compaction_max_time = "
            f"{prep.compaction_max_time} s (last pressure {p_last:.4g} N/m, target {p_target:.4g}; "
            f"coordination {iv['coordination'][-1]:.3f}, kinetic energy "
            f"{iv['kinetic_energy_end'][-1]:.3g} J, peak speed {iv['speed_max_end'][-1]:.3g} m/s): raise compaction_max_time or "
            f"lower compaction_rate")
    history = dict(
        time=iv["time"], pressure=0.5 * (iv["stress"][:, 0, 0] + iv["stress"][:, 1, 1]),
        area_fraction=iv["area_fraction"], coordination=iv["coordination"],
        kinetic_energy=iv["kinetic_energy_end"],
    )
    return out, dict(compact_dt=res.dt, compact_steps=res.steps, prep_cn=phase.cn,
                     history=history)


def relax(state: State, prep: Preparation, mu: float,
          progress: Optional[Callable[[dict], None]] = None,
          threads: int = 1) -> tuple[State, dict]:
    """Viscous-plastic relaxation at zero strain rate until every disk is slower than
    ``rest_speed``. ``threads``: the kernel's (Phase.threads; the same bits on any count)."""
    n_int = max(1, round(prep.relax_max_time / prep.relax_interval))
    phase = Phase(
        law="viscous_plastic", duration=n_int * prep.relax_interval,
        interval=prep.relax_interval, strain_rate=(0.0, 0.0), mu=mu, kv=prep.kv, ks=prep.ks,
        pstar=prep.pstar, safety_factor=prep.safety_factor, margin=prep.margin,
        drag=prep.drag, stop=Stop(speed_max=prep.rest_speed), threads=threads,
    )
    out, res = run_phase(state, phase, progress)
    if res.status != "stopped":
        raise RuntimeError(
            f"the sample did not come to rest within relax_max_time = {prep.relax_max_time} s "
            f"(peak speed {res.intervals['speed_max_end'][-1]:.3g} m/s, rest_speed "
            f"{prep.rest_speed}): raise relax_max_time")
    return out, dict(relax_dt=res.dt, relax_steps=res.steps,
                     relax_speed_max=float(res.intervals["speed_max_end"][-1]))


# The preparation parameters each stage uses. The workflow passes each stage these and those of
# the stages before it (:func:`source_keys`: what the identity check compares), so that changing
# a later stage's parameter never reruns an earlier stage.
STAGE_KEYS = {
    "fill": ("n_disks", "mean_diameter", "rho", "fill_area_fraction", "aspect_ratio",
             "fill_speed"),
    "compact": ("ks", "kn", "damping_ratio", "compaction_rate", "compaction_mu", "drag", "stop_pressure",
                "stop_tolerance", "stop_coordination", "stop_speed", "compaction_interval",
                "compaction_max_time", "safety_factor", "margin"),
    "relax": ("ks", "pstar", "kv", "drag", "relax_interval", "relax_max_time", "rest_speed",
              "safety_factor", "margin"),
}


def source_keys(stage: str, prep: Optional["Preparation"] = None) -> tuple:
    """The parameters of ``stage`` and of every stage before it (each once, in order), with
    the fill's size fields of ``prep``'s distribution (none for eq. 9)."""
    keys = [k for s in STAGES[: STAGES.index(stage) + 1] for k in _stage_keys(s, prep)]
    return tuple(dict.fromkeys(keys))


def _stage_keys(stage: str, prep: Optional["Preparation"]) -> tuple:
    sizes = prep.size_keys() if prep is not None and stage == "fill" else ()
    return STAGE_KEYS[stage] + sizes


def attr_value(v):
    """netCDF attributes cannot be None: an unset choice is stored as "none"."""
    return "none" if v is None else v


def stage_parameters(prep: "Preparation", stage: str, mu: Optional[float] = None) -> dict:
    """The parameters a stage used; the compaction's friction as the number it used."""
    out = {k: getattr(prep, k) for k in _stage_keys(stage, prep)}
    if "compaction_mu" in out:
        out["compaction_mu"] = compaction_friction(prep, mu)
    return out


def sample_name(mu: Optional[float], n_disks: int, seed: int) -> str:
    """File name of a sample under results/samples/<stage>/: ``mu{mu}_N{n}_seed{seed}.nc``,
    or ``N{n}_seed{seed}.nc`` for a stage that has no friction (``mu`` None: the fill).
    ``mu`` is the sample's friction for a relaxed sample and the compaction's friction for a
    compacted one."""
    return (f"mu{mu:g}_" if mu is not None else "") + f"N{n_disks}_seed{seed}.nc"


def stage_sample(state: State, prep: Preparation, mu: Optional[float], seed: int, stage: str,
                 extra: Optional[dict] = None, inherited: Optional[dict] = None) -> io.Sample:
    """The stored form of one stage: ``state`` with its attributes (the stage's parameters,
    the contact summary, ``extra``, ``inherited`` from earlier stages, provenance) and the
    compaction history (``extra["history"]``). Only a relaxed sample has a friction ``mu``
    (the fill has none; the compaction records the one it used as ``prep_compaction_mu``)."""
    attrs = dict(stage=stage, n_disks=state.n, seed=int(seed))
    if stage == "relax":
        attrs["mu"] = float(mu)
    attrs.update(inherited or {})
    attrs.update({f"prep_{k}": attr_value(v) for k, v in stage_parameters(prep, stage, mu).items()})
    attrs["area_fraction"] = state.area_fraction
    if state.pairs is not None:
        attrs.update(contact_summary(state))
    attrs["kinetic_energy"] = float(
        0.5 * np.sum(state.mass * np.sum(state.v**2, axis=1)) + 0.5 * np.sum(state.inertia * state.omega**2))
    extra = dict(extra or {})
    history = extra.pop("history", {})
    attrs.update(extra)
    attrs.update(io.provenance())
    return io.Sample(state, attrs, history)


def prepare(prep: Preparation, mu: float, seed: int) -> io.Sample:
    """Fill, compact and relax one sample in memory, as the workflow's three stages do."""
    sample = None
    for stage in STAGES:
        sample = prepare_stage(stage, prep, mu, seed, sample)
    return sample


def prepare_stage(stage: str, prep: Preparation, mu: Optional[float], seed: int,
                  source: Optional[io.Sample] = None, threads: int = 1) -> io.Sample:
    """Run one stage (``fill`` from nothing; ``compact`` and ``relax`` from the previous
    stage's sample) and return its sample, ready to write with :func:`floedem.data.io.write_sample`.

    ``mu`` is the sample's friction: the relaxation needs it; the compaction only when
    ``prep.compaction_mu`` is None; the fill never (None is accepted where it is not used).
    The source must have the same seed and have been made with the same preparation
    (:func:`check_source`). Progress goes to this module's logger (INFO), at most a line a
    second. ``threads``: the kernel's (Phase.threads; the same bits on any count)."""
    if stage not in STAGES:
        raise ValueError(f"stage must be one of {STAGES}, got {stage!r}")
    if stage == "relax" and mu is None:
        raise ValueError("the relaxation needs the sample's friction mu")
    if stage == "compact":
        compaction_friction(prep, mu)  # a missing mu is an error before any work
    t0 = _time.perf_counter()

    last = [t0]

    def report(info):  # at most one line a second
        now = _time.perf_counter()
        if now - last[0] < 1.0:
            return
        last[0] = now
        logger.info(f"[{stage}] t = {info['time']:.4f} s  area fraction {info['area_fraction']:.4f}  "
            f"mean stress {info['pressure']:.4g} N/m  coordination {info['coordination']:.3f}")

    if stage == "fill":
        state, extra = fill(prep, seed), {}
    else:
        if source is None:
            raise ValueError(f"stage {stage!r} needs the previous stage's sample")
        check_source(source, prep, mu, seed, STAGES[STAGES.index(stage) - 1])
        state = source.state.copy()
        if stage == "compact":
            state, extra = compact(state, prep, mu, report, threads)
        else:
            state, extra = relax(state, prep, mu, report, threads)
            extra["history"] = source.history
    inherited = {} if source is None else {
        k: v for k, v in source.attrs.items()
        if k.startswith(("prep_", "compact_", "wall_time_"))}
    if source is not None:
        inherited[f"wall_time_{STAGES[STAGES.index(stage) - 1]}_s"] = source.attrs["wall_time_s"]
    extra["wall_time_s"] = _time.perf_counter() - t0
    sample = stage_sample(state, prep, mu, seed, stage, extra, inherited)
    a = sample.attrs
    logger.info(f"[{stage}] done in {a['wall_time_s']:.2f} s: N = {a['n_disks']}, area fraction "
        f"{a['area_fraction']:.4f}" + (f", coordination {a['coordination']:.3f}, rattlers "
        f"{a['n_rattlers']}, mean overlap {a['overlap_mean']:.4f} d" if "coordination" in a else ""))
    return sample


def check_source(source: io.Sample, prep: Preparation, mu: Optional[float], seed: int,
                 stage: str) -> None:
    """The identity of a stage's source: the expected stage, the seed, and the preparation
    it was made with (every ``prep_<name>`` it records against ``prep``; the compaction's
    friction against :func:`compaction_friction`). The sample's own mu is not part of it:
    every friction value relaxes from the same frictionless compaction."""
    a = source.attrs
    if a.get("stage") != stage:
        raise ValueError(f"expected a {stage!r} sample, got stage {a.get('stage')!r}")
    if int(a["seed"]) != seed:
        raise ValueError(f"the {stage} sample has seed {a['seed']}, the requested seed is {seed}")
    if stage == "compact" and "prep_compaction_mu" not in a:
        raise ValueError("the compact sample does not record its compaction friction "
                         "(prep_compaction_mu): make it again with this version")
    fields = {f.name for f in dataclasses.fields(Preparation)}
    wrong = []
    made_kind = a.get("prep_size_distribution", "eq9")
    if str(made_kind) != prep.size_distribution:  # a default sample records no distribution
        wrong.append(f"size_distribution = {made_kind!r} in the sample, "
                     f"{prep.size_distribution!r} requested")
    for key, made in a.items():
        name = key[len("prep_"):]
        if not key.startswith("prep_") or name not in fields or name == "size_distribution":
            continue  # (prep_cn: derived from kn and the masses)
        wanted = compaction_friction(prep, mu) if name == "compaction_mu" else getattr(prep, name)
        if not _same(made, wanted):
            wrong.append(f"{name} = {_show(made)} in the sample, {_show(wanted)} requested")
    if wrong:
        raise ValueError(f"the {stage} sample was made with another preparation: "
                         + "; ".join(wrong) + " (give every stage the same preparation)")


def _show(v) -> str:
    return repr(v) if isinstance(v, str) else f"{float(v):g}"


def _same(made, wanted) -> bool:
    if isinstance(made, str) or wanted is None:
        return str(made) == str(attr_value(wanted))
    return float(made) == float(wanted)
