"""The infinite-viscosity limit (docs/implicit.md, "The infinite-viscosity limit"):
``snakemake -j2 limit``.

kv = infinity is a limit, not a run (docs/implicit.md): the damping set's sweep (one mu, the
strain-rate ratios of the programme, one orientation, the relaxed samples of the programme)
runs with the implicit scheme at increasing kv, all at one step (the implicit step does not
depend on kv) and the kv = 2000 timing; the yield-curve points (:func:`floedem.analysis.
yield_point`) are extrapolated in 1/kv (:func:`extrapolate`); explicit runs check the implicit
ones where both exist; the paper's kv (2000) runs on to a longer time (is it at a steady state
at its duration?). :func:`limit_verdict` answers claim 8 of docs/claims.md from the table:
how far the kv = 2000 points are from the limit, against the seeds' standard error.

Stresses in the tables are in P*/m^2 (the paper's unit), in the netCDF files in N m-1.
"""

from __future__ import annotations

import logging
import math
import warnings
from dataclasses import dataclass, fields
from typing import Iterable, Mapping, Optional, Sequence

import numpy as np
import pandas as pd
import xarray as xr

from ..core import EXPLICIT, IMPLICIT, SolverSettings
from ..data import io
from ..analysis import experiment_principal, mean_se, paired, richardson, yield_point
from ..claims import SEEDS, Row, Test
from ..claims.significance import ONE_SAMPLE_T
from ..runs.checks import ChatterWarning, SlipWarning
from ..runs.experiment import Experiment, run_experiment
from ..runs.step_check import StepCheckWarning
from ..core.numbers import is_finite

logger = logging.getLogger(__name__)

LIMIT = "limit"
TABLE_COLUMNS = ["kv", "ratio", "sigma_c", "sigma_v", "sigma_dev", "n_runs", "scheme", "flagged",
                 "sigma_c_se", "sigma_v_se", "sigma_dev_se"]
QUANTITIES = ("sigma_c", "sigma_v", "sigma_dev", "mean_stress")
# the per-run numbers a job file carries besides the stress series
_RUN_VARS = {
    "sigma_c": ("N m-1", "yield-curve point: principal stress on the constant-rate axis"),
    "sigma_v": ("N m-1", "yield-curve point: principal stress on the variable-rate axis"),
    "sigma_dev": ("N m-1", "yield-curve point: (sigma_c - sigma_v) / 2"),
    "failing_fraction": ("1", "fraction of contacts at the plastic limit (same window)"),
    "steps": ("1", "time steps"),
    "dt": ("s", "time step"),
    "kernel_s": ("s", "kernel wall time of the experiment"),
    "solver_sweeps_mean": ("1", "mean solver sweeps per step (0: explicit)"),
    "solver_residual_max": ("1", "largest final solver residual of a step, units of P*"),
    "flagged": ("1", "the experiment's flag (floedem.runs.flags.is_flagged)"),
}


def _positive(name: str, v, allow_zero: bool = False, integer: bool = False) -> None:
    ok = is_finite(v) and (v >= 0 if allow_zero else v > 0) and (not integer or float(v) == int(v))
    if not ok:
        raise ValueError(f"limit: {name} must be a {'non-negative' if allow_zero else 'positive'}"
                         f" finite {'integer' if integer else 'number'}, got {v!r}")


@dataclass(frozen=True)
class ExplicitCheck:
    """Explicit runs at one kv for some seeds (all ratios, or those given)."""

    kv: float
    seeds: tuple
    ratios: Optional[tuple] = None


@dataclass(frozen=True)
class LimitStudy:
    """The settings of the study (config ``limit:``; the ratios are the programme's e_v / e_c)."""

    ratios: tuple
    seeds: tuple
    mu: float = 0.5
    kv: tuple = (250.0, 500.0, 1000.0, 2000.0, 1e4, 1e5, 1e6)
    reference_kv: float = 2000.0       # the paper's conjecture is about this curve
    e_c: float = 0.02
    orientation: str = "x"
    duration: float = 0.03
    interval: float = 0.002
    long_duration: float = 0.1         # the reference kv run on to this time
    safety_factor: float = 0.5         # of floedem.implicit_time_step
    # the study's solve: tighter than the kernel's default, the kv steps of the limit are ~0.1%
    solver: SolverSettings = SolverSettings(tolerance=1e-4, max_sweeps=1000, relaxation=1.5)
    explicit_safety_factor: float = 0.3   # of eq. (10)
    explicit: tuple = ()               # ExplicitCheck, ...
    noise_floor: float = 0.002         # relative: a change below it (or 2 SE) is noise
    tolerance: float = 0.05            # claim 8: relative distance from the limit
    margin: float = 0.1
    ks: float = 2.5e5
    pstar: float = 0.00625

    def __post_init__(self):
        try:  # a mapping of the solver's fields (the config's limit.implicit.solver)
            object.__setattr__(self, "solver", SolverSettings.of(self.solver))
        except ValueError as e:
            raise ValueError(f"limit: implicit.{e}") from None
        self.validate()

    def validate(self) -> None:
        if not self.ratios:
            raise ValueError("limit: no strain-rate ratios")
        for r in self.ratios:
            if not is_finite(r):
                raise ValueError(f"limit: ratios must be finite numbers, got {r!r}")
        if not self.seeds:
            raise ValueError("limit: seeds must not be empty")
        for s in self.seeds:
            _positive("seeds", s, allow_zero=True, integer=True)
        if len(self.kv) < 3:
            raise ValueError(f"limit: kv needs at least three values to extrapolate, got "
                             f"{list(self.kv)}")
        for k in self.kv:
            _positive("kv", k)   # kv = inf is the limit, not a run (docs/implicit.md)
        if sorted(self.kv) != list(self.kv) or len(set(self.kv)) != len(self.kv):
            raise ValueError(f"limit: kv must increase, got {list(self.kv)}")
        if self.reference_kv not in self.kv:
            raise ValueError(f"limit: reference_kv {self.reference_kv:g} is not one of kv "
                             f"{list(self.kv)}")
        for name in ("mu", "noise_floor"):
            _positive(name, getattr(self, name), allow_zero=True)
        for name in ("e_c", "duration", "interval", "long_duration", "safety_factor",
                     "explicit_safety_factor", "tolerance", "margin", "ks", "pstar"):
            _positive(name, getattr(self, name))
        try:
            self.solver.validate()
        except ValueError as e:
            raise ValueError(f"limit: implicit.{e}") from None
        if self.orientation not in ("x", "y"):
            raise ValueError(f"limit: orientation must be 'x' or 'y', got {self.orientation!r}")
        if self.long_duration < self.duration:
            raise ValueError(f"limit: long_duration {self.long_duration:g} s is shorter than "
                             f"duration {self.duration:g} s")
        for c in self.explicit:
            _positive("explicit kv", c.kv)
            for s in c.seeds:
                if s not in self.seeds:
                    raise ValueError(f"limit: explicit check at kv {c.kv:g}: seed {s} is not "
                                     f"one of the study's seeds {list(self.seeds)}")
            for r in c.ratios or ():
                if not any(math.isclose(r, q, abs_tol=1e-12) for q in self.ratios):
                    raise ValueError(f"limit: explicit check at kv {c.kv:g}: ratio {r:g} is not "
                                     f"one of the study's ratios {list(self.ratios)}")

    @classmethod
    def from_config(cls, section: Mapping, ratios: Sequence[float], e_c: float,
                    constants: Optional[Mapping] = None) -> "LimitStudy":
        """The config's ``limit:`` section; ``ratios`` and ``e_c`` of ``experiments:``,
        ``ks`` and ``pstar`` of ``constants:``."""
        s = dict(section)
        implicit = dict(s.pop("implicit", {}))
        explicit = dict(s.pop("explicit", {}))
        known = {f.name for f in fields(cls)} - {"ratios", "e_c", "explicit", "ks", "pstar",
                                                 "solver"}
        unknown = (set(s) - known) | {f"implicit.{k}" for k in set(implicit) - {"safety_factor",
                                                                                 "solver"}}
        if unknown:
            raise ValueError(f"limit: unknown key(s) {sorted(unknown)}")
        checks = tuple(ExplicitCheck(kv=float(c["kv"]), seeds=tuple(int(x) for x in c["seeds"]),
                                     ratios=tuple(float(r) for r in c["ratios"])
                                     if c.get("ratios") else None)
                       for c in explicit.get("runs", []))
        floats = {f.name for f in fields(cls) if isinstance(f.default, float)}
        kw = {k: (tuple(float(x) for x in v) if k == "kv" else
                  tuple(int(x) for x in v) if k == "seeds" else
                  float(v) if k in floats and isinstance(v, (int, float)) else v)
              for k, v in s.items()}
        if "safety_factor" in explicit:
            kw["explicit_safety_factor"] = float(explicit["safety_factor"])
        if "safety_factor" in implicit:
            implicit["safety_factor"] = float(implicit["safety_factor"])
        c = dict(constants or {})
        consts = {k: float(c[k]) for k in ("ks", "pstar") if k in c}
        return cls(ratios=tuple(float(r) for r in ratios), e_c=float(e_c), explicit=checks,
                   **consts, **kw, **implicit)

    # ----------------------------------------------------------------------------------
    def experiment(self, kv: float, ratio: float, scheme: str = IMPLICIT,
                   duration: Optional[float] = None) -> Experiment:
        """One run of the study (the kv = 2000 interval at every kv)."""
        _positive("kv", kv)
        common = dict(mu=self.mu, kv=float(kv), e_c=self.e_c, e_v=self.e_c * float(ratio),
                      orientation=self.orientation, duration=duration or self.duration,
                      interval=self.interval, margin=self.margin, ks=self.ks, pstar=self.pstar,
                      set="limit")
        if scheme == EXPLICIT:
            return Experiment(**common, safety_factor=self.explicit_safety_factor)
        if scheme != IMPLICIT:
            raise ValueError(f"scheme must be {IMPLICIT!r} or {EXPLICIT!r}, got {scheme!r}")
        return Experiment(**common, scheme=IMPLICIT, safety_factor=self.safety_factor,
                          solver=self.solver)

    def implicit_runs(self) -> list:
        """Every implicit run of one seed at the study's duration: (kv, ratio)."""
        return [(kv, r) for kv in self.kv for r in self.ratios]

    def explicit_runs(self, kv: float, seed: int) -> list:
        """The explicit checks of one kv and seed: (kv, ratio)."""
        ratios = []
        for c in self.explicit:
            if math.isclose(c.kv, kv) and seed in c.seeds:
                ratios += list(c.ratios or self.ratios)
        return [(float(kv), r) for r in dict.fromkeys(ratios)]

    def explicit_jobs(self) -> list:
        """(kv, seed) of every explicit job."""
        return list(dict.fromkeys((c.kv, s) for c in self.explicit for s in c.seeds))


# --------------------------------------------------------------------------------------
# the runs of one job
# --------------------------------------------------------------------------------------


def run_set(sample: io.Sample, study: LimitStudy, runs: Iterable[tuple], scheme: str,
            duration: Optional[float] = None, sample_file: str = "") -> xr.Dataset:
    """The runs (kv, ratio) of one sample in one scheme, as one dataset: per run the
    yield-curve point and the cost, per run and interval the principal stresses by role
    (dims ``run``, ``interval``)."""
    runs = list(runs)
    if not runs:
        raise ValueError("run_set: no runs")
    points, series = [], []
    for kv, ratio in runs:
        exp = study.experiment(kv, ratio, scheme, duration)
        with warnings.catch_warnings():
            # the flag is carried (``flagged``), the warning would repeat it per run
            for category in (ChatterWarning, SlipWarning, StepCheckWarning):
                warnings.simplefilter("ignore", category)
            ds = run_experiment(sample, exp, sample_file=sample_file)
        p, a = yield_point(ds), ds.attrs
        points.append(dict(sigma_c=p["sigma_c"], sigma_v=p["sigma_v"], sigma_dev=p["sigma_dev"],
                           failing_fraction=p["failing_fraction"], steps=int(a["steps"]),
                           dt=float(a["dt"]), kernel_s=float(a["wall_time_s"]),
                           solver_sweeps_mean=float(a["solver_sweeps_mean"]),
                           solver_residual_max=float(a["solver_residual_max"]),
                           flagged=int(a["flagged"])))
        pr = experiment_principal(ds)
        series.append((ds["time"].values, pr["sigma_c"].values, pr["sigma_v"].values))
        logger.info("%s kv %g ratio %+g: sigma_c %.4g, sigma_v %.4g P*/m^2, %d steps, "
                    "%.1f sweeps per step, kernel %.2f s%s", scheme, kv, ratio,
                    p["sigma_c"] / study.pstar, p["sigma_v"] / study.pstar, a["steps"],
                    a["solver_sweeps_mean"], a["wall_time_s"], " FLAGGED" if a["flagged"] else "")
    time = series[0][0]
    data = {k: xr.Variable(("run",), np.array([p[k] for p in points]), {"units": u,
                                                                         "long_name": ln})
            for k, (u, ln) in _RUN_VARS.items()}
    for j, name in ((1, "sigma_c_series"), (2, "sigma_v_series")):
        data[name] = xr.Variable(("run", "interval"), np.stack([s[j] for s in series]),
                                 {"units": "N m-1", "long_name": f"interval average of "
                                  f"{name[:7]} (principal stress by role)"})
    ds = xr.Dataset(data, coords=dict(
        kv=("run", np.array([float(k) for k, _ in runs]), {"units": "N s m-1",
                                                             "long_name": "normal viscosity"}),
        ratio=("run", np.array([float(r) for _, r in runs]), {"units": "1",
                                                               "long_name": "e_v / e_c"}),
        time=("interval", time, {"units": "s", "long_name": "end of the averaging interval"})))
    ds.attrs.update(scheme=scheme, seed=int(sample.attrs["seed"]),
                    n_disks=int(sample.attrs["n_disks"]), sample_file=str(sample_file),
                    **_settings(study, duration))
    ds.attrs.update(io.provenance())
    return ds


def _settings(study: LimitStudy, duration: Optional[float] = None) -> dict:
    """The study's settings as netCDF attributes (numbers and text only)."""
    out = {}
    for f in fields(study):
        v = getattr(study, f.name)
        if f.name == "solver":  # as the attributes limit_solver_tolerance, ...
            for k, x in v.flat().items():
                out[f"limit_{k}"] = "inf" if isinstance(x, float) and math.isinf(x) else x
            continue
        if f.name == "explicit":
            v = "; ".join(f"kv {c.kv:g} seeds {list(c.seeds)} ratios "
                          f"{list(c.ratios) if c.ratios else 'all'}" for c in v) or "none"
        elif isinstance(v, tuple):
            v = np.array(v, float)
        elif isinstance(v, float) and math.isinf(v):
            v = "inf"
        out[f"limit_{f.name}"] = v
    out["duration"] = float(duration or study.duration)
    return out


# --------------------------------------------------------------------------------------
# tables
# --------------------------------------------------------------------------------------


def points(datasets: Iterable[xr.Dataset], pstar: float) -> pd.DataFrame:
    """One row per run: scheme, seed, kv, ratio, the yield point in P*/m^2 (and the mean
    stress (sigma_c + sigma_v) / 2), failing_fraction, the cost and the flag."""
    frames = []
    for ds in datasets:
        df = pd.DataFrame({k: ds[k].values for k in ("kv", "ratio", *_RUN_VARS)})
        for k in ("sigma_c", "sigma_v", "sigma_dev"):
            df[k] = df[k] / pstar
        df["mean_stress"] = 0.5 * (df["sigma_c"] + df["sigma_v"])
        df.insert(0, "seed", int(ds.attrs["seed"]))
        df.insert(0, "scheme", str(ds.attrs["scheme"]))
        frames.append(df)
    return pd.concat(frames, ignore_index=True)


def seed_means(pts: pd.DataFrame) -> pd.DataFrame:
    """Per (scheme, kv, ratio): the means over the seeds, their standard errors (NaN kept),
    the number of runs and whether any is flagged."""
    rows = []
    for (scheme, kv, ratio), g in pts.groupby(["scheme", "kv", "ratio"], sort=True):
        row = dict(kv=kv, ratio=ratio, n_runs=len(g), scheme=scheme, flagged=int(g["flagged"].any()))
        for q in QUANTITIES:
            row[q] = float(g[q].mean())
            row[f"{q}_se"] = mean_se(g[q], finite_only=False).se
        rows.append(row)
    return pd.DataFrame(rows)


@dataclass(frozen=True)
class Extrapolation:
    """The limit of a quantity as kv -> infinity and the rate p of its approach,
    s(kv) = s_inf + A kv^-p. ``method``: ``converged`` (the last change is noise: the limit
    is the last kv's value), ``richardson`` (three largest kv), or ``not converged``."""

    limit: float
    rate: float
    method: str
    last_change: float
    noise: float


def extrapolate(kv: Sequence[float], value: Sequence[float], noise: float) -> Extrapolation:
    """The limit of ``value`` as ``kv`` -> infinity (kv increasing, at least three).

    Where the change between the two largest kv is within ``noise``, the sweep has converged
    to its noise: the limit is the last value, and the rate the log-log slope of
    |s - s_inf| against 1/kv over the kv where it is above the noise (NaN with fewer than two).
    Otherwise Richardson extrapolation in 1/kv through the three largest kv (rate: its p)."""
    k, v = np.asarray(kv, float), np.asarray(value, float)
    if k.size < 3 or k.size != v.size:
        raise ValueError(f"extrapolate: needs three or more (kv, value) pairs, got {k.size}")
    if not (np.all(np.isfinite(k)) and np.all(k > 0) and np.all(np.diff(k) > 0)):
        raise ValueError(f"extrapolate: kv must be positive, finite and increasing, got {k}")
    if not np.all(np.isfinite(v)):
        raise ValueError(f"extrapolate: values must be finite, got {v}")
    if not (noise >= 0 and math.isfinite(noise)):
        raise ValueError(f"extrapolate: noise must be >= 0 and finite, got {noise!r}")
    last = float(v[-1] - v[-2])
    if abs(last) <= noise:
        limit, method = float(v[-1]), "converged"
        d = np.abs(v - limit)
        above = d > noise
        rate = math.nan
        if above.sum() >= 2:
            rate = float(np.polyfit(np.log(1.0 / k[above]), np.log(d[above]), 1)[0])
        return Extrapolation(limit, rate, method, last, float(noise))
    limit, rate, _ = richardson(k[-3:], v[-3:], (0.01, 10.0), toward="infinity")
    method = "richardson" if math.isfinite(limit) else "not converged"
    return Extrapolation(limit, rate, method, last, float(noise))


def fit_table(pts: pd.DataFrame, study: LimitStudy) -> pd.DataFrame:
    """Per ratio and quantity (sigma_c, sigma_v, sigma_dev, mean_stress; P*/m^2), the
    extrapolation of the implicit seed means in 1/kv. The noise of a quantity is the larger
    of two standard errors of the per-seed change between the two largest kv (paired seeds)
    and ``noise_floor`` times the last mean stress."""
    imp = pts[pts["scheme"] == IMPLICIT]
    kv_hi, kv_lo = study.kv[-1], study.kv[-2]
    rows = []
    for ratio, g in imp.groupby("ratio", sort=True):
        means = g.groupby("kv")[list(QUANTITIES)].mean().reindex(list(study.kv))
        scale = abs(float(means["mean_stress"].iloc[-1]))
        for q in QUANTITIES:
            hi = g[g["kv"] == kv_hi].set_index("seed")[q]
            lo = g[g["kv"] == kv_lo].set_index("seed")[q]
            se = paired(lo, hi, finite_only=False).se
            noise = max(2 * se if math.isfinite(se) else 0.0, study.noise_floor * scale)
            e = extrapolate(study.kv, means[q].values, noise)
            ref = float(means[q].loc[study.reference_kv])
            rows.append(dict(ratio=ratio, quantity=q, limit=e.limit, rate=e.rate,
                             method=e.method, last_change=e.last_change, noise=e.noise,
                             reference_kv=study.reference_kv, reference_value=ref,
                             reference_distance=ref - e.limit,
                             reference_relative=(ref - e.limit) / scale if scale else math.nan))
    return pd.DataFrame(rows)


def limit_table(pts: pd.DataFrame, fits: pd.DataFrame, study: LimitStudy) -> pd.DataFrame:
    """``results/tables/kv_limit.csv``: the seed means per (kv, ratio, scheme) and, with
    kv = inf and scheme ``limit``, the extrapolated limit (its standard errors those of the
    largest kv where the sweep has converged to noise, else NaN)."""
    means = seed_means(pts)
    rows = []
    last = means[(means["scheme"] == IMPLICIT) & (means["kv"] == study.kv[-1])].set_index("ratio")
    for ratio, g in fits.groupby("ratio", sort=True):
        f = g.set_index("quantity")
        row = dict(kv=math.inf, ratio=ratio, n_runs=int(last.loc[ratio, "n_runs"]), scheme=LIMIT,
                   flagged=int(last.loc[ratio, "flagged"]))
        for q in QUANTITIES:
            row[q] = float(f.loc[q, "limit"])
            row[f"{q}_se"] = float(last.loc[ratio, f"{q}_se"]) \
                if f.loc[q, "method"] == "converged" else math.nan
        rows.append(row)
    out = pd.concat([means, pd.DataFrame(rows)], ignore_index=True)
    order = {IMPLICIT: 0, EXPLICIT: 1, LIMIT: 2}
    out = out.sort_values(["scheme", "kv", "ratio"], key=lambda c: c.map(order)
                          if c.name == "scheme" else c, ascending=[True, True, False])
    return out[TABLE_COLUMNS].reset_index(drop=True)


def check_table(pts: pd.DataFrame) -> pd.DataFrame:
    """Explicit against implicit, run by run where both exist (same seed, kv, ratio): the
    differences of sigma_c, sigma_v and of the mean stress, relative to the explicit run's
    mean stress."""
    key = ["seed", "kv", "ratio"]
    e = pts[pts["scheme"] == EXPLICIT].set_index(key)
    i = pts[pts["scheme"] == IMPLICIT].set_index(key)
    both = e.merge(i, left_index=True, right_index=True, suffixes=("_explicit", "_implicit"))
    out = pd.DataFrame(index=both.index)
    for q in ("sigma_c", "sigma_v", "mean_stress", "sigma_dev"):
        out[f"{q}_change"] = (both[f"{q}_implicit"] - both[f"{q}_explicit"]) \
            / both["mean_stress_explicit"]
    out = out.join(both[["kernel_s_explicit", "kernel_s_implicit"]])
    return out.reset_index()


# --------------------------------------------------------------------------------------
# claim 8
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class LimitVerdict:
    """How far the kv = ``kv`` points are from the limit. ``distance``: the rms over the
    ratios of sqrt(d sigma_c^2 + d sigma_v^2) between the kv points and the limit (P*/m^2);
    ``standard_error``: the rms over the ratios of sqrt(se_c^2 + se_v^2) of the kv points
    (the seeds' scatter); ``z`` their quotient; ``relative`` the distance over the rms mean
    stress. ``verdict``: ``within the seeds' noise`` (z <= 2), ``resolved`` (z > 2) or ``not
    resolved`` (a NaN: no limit, or one seed)."""

    kv: float
    distance: float
    standard_error: float
    z: float
    relative: float
    relative_se: float
    verdict: str
    n_ratios: int


def limit_verdict(table: pd.DataFrame, kv: float = 2000.0) -> LimitVerdict:
    """Claim 8 of docs/claims.md from ``results/tables/kv_limit.csv`` (:func:`limit_table`):
    the distance of the implicit kv points from the limit rows, against the seeds' standard
    error of the kv points."""
    t = table[table["scheme"].isin([IMPLICIT, LIMIT])]
    at = t[(t["scheme"] == IMPLICIT) & np.isclose(t["kv"].astype(float), kv)].set_index("ratio")
    lim = t[t["scheme"] == LIMIT].set_index("ratio")
    ratios = sorted(set(at.index) & set(lim.index))
    if not ratios:
        raise ValueError(f"limit_verdict: the table has no implicit kv = {kv:g} rows with a "
                         f"limit row of the same ratio")
    at, lim = at.loc[ratios], lim.loc[ratios]
    d2 = (at["sigma_c"] - lim["sigma_c"]) ** 2 + (at["sigma_v"] - lim["sigma_v"]) ** 2
    se2 = at["sigma_c_se"] ** 2 + at["sigma_v_se"] ** 2
    p2 = (0.5 * (at["sigma_c"] + at["sigma_v"])) ** 2
    dist, se, scale = (math.sqrt(float(x.mean())) for x in (d2, se2, p2))
    z = dist / se if se > 0 else math.nan
    word = "not resolved" if not math.isfinite(z) else \
        "within the seeds' noise" if z <= 2 else "resolved"
    return LimitVerdict(kv=float(kv), distance=dist, standard_error=se, z=z,
                        relative=dist / scale, relative_se=se / scale, verdict=word,
                        n_ratios=len(ratios))


def claim_row(table: pd.DataFrame, kv: float = 2000.0, tolerance: float = 0.05):
    """Claim 8 as a row of the claims table (:class:`floedem.claims.Row`): the relative
    distance of the kv curve from the limit, within ``tolerance`` (config
    ``limit.tolerance``), its uncertainty the seeds' relative standard error; the detail
    gives the distance in standard errors; flagged where a flagged run made a kv point.
    The limit target writes it to ``results/tables/kv_limit_claim.csv``, the direct test of
    the claim beside the claims table's (docs/claims.md)."""
    v = limit_verdict(table, kv)
    at = table[(table["scheme"] == IMPLICIT) & np.isclose(table["kv"].astype(float), kv)]
    flagged = bool(at["flagged"].astype(bool).any()) if "flagged" in at else False
    seeds = int(at["n_runs"].min()) if "n_runs" in at and len(at) else 0
    return Row(f"kv{kv:g}_at_infinite_viscosity_limit", 8,
               "the yield curve for kv = 2000 is approaching the limit for infinite viscosity",
               f"rms distance of the kv = {kv:g} points from the extrapolated kv -> infinity "
               "limit (implicit scheme), over the rms mean stress",
               value=v.relative, uncertainty=v.relative_se, direction="within",
               tolerance=tolerance, n=v.n_ratios, uncertainty_from=SEEDS,
               detail=(f"distance {v.distance:.3g} P*/m^2 = {v.z:.2g} standard errors of the "
                       f"seeds ({v.standard_error:.3g} P*/m^2): {v.verdict}"),
               flagged=flagged, test=Test(ONE_SAMPLE_T, df=float(seeds - 1)))


# --------------------------------------------------------------------------------------
# the long runs: a steady state at the duration?
# --------------------------------------------------------------------------------------


def long_table(datasets: Iterable[xr.Dataset], study: LimitStudy) -> pd.DataFrame:
    """``results/tables/kv2000_long.csv``: per ratio and window, the seed means of the
    yield point averaged over the window's intervals (P*/m^2) and their standard errors:
    ``standard`` (the intervals after the first up to the study's duration, the point of
    the programme), ``late`` (from the duration to the end), ``last`` (the last interval
    alone); ``change`` (late minus standard, relative to the standard mean stress) with
    ``change_se``; ``drift``: the per-seed slope of the mean stress over the late window,
    relative to it, per 0.01 s, and ``drift_se``."""
    per = []
    for ds in datasets:
        t = ds["time"].values
        dt_int = float(ds.attrs["limit_interval"])
        windows = dict(standard=(t > dt_int * 1.5) & (t <= study.duration * (1 + 1e-9)),
                       late=t > study.duration * (1 + 1e-9), last=t == t[-1])
        for r, ratio in enumerate(ds["ratio"].values):
            c = ds["sigma_c_series"].values[r] / study.pstar
            v = ds["sigma_v_series"].values[r] / study.pstar
            for w, sel in windows.items():
                m = 0.5 * (c[sel] + v[sel])
                slope = np.polyfit(t[sel], m, 1)[0] * 0.01 / m.mean() if sel.sum() > 2 \
                    else math.nan
                per.append(dict(ratio=float(ratio), window=w, seed=int(ds.attrs["seed"]),
                                t_start=float(t[sel][0] - dt_int), t_end=float(t[sel][-1]),
                                sigma_c=c[sel].mean(), sigma_v=v[sel].mean(),
                                mean_stress=m.mean(), drift=slope))
    per = pd.DataFrame(per)
    std = per[per["window"] == "standard"].set_index(["ratio", "seed"])
    rows = []
    for (ratio, w), g in per.groupby(["ratio", "window"], sort=False):
        gi = g.set_index(["ratio", "seed"])
        change = (gi["mean_stress"] - std["mean_stress"].loc[gi.index]) \
            / std["mean_stress"].loc[gi.index]
        rows.append(dict(ratio=ratio, window=w, t_start=g["t_start"].iloc[0],
                         t_end=g["t_end"].iloc[0], n_runs=len(g),
                         sigma_c=g["sigma_c"].mean(), sigma_v=g["sigma_v"].mean(),
                         sigma_dev=0.5 * (g["sigma_c"] - g["sigma_v"]).mean(),
                         mean_stress=g["mean_stress"].mean(),
                         sigma_c_se=mean_se(g["sigma_c"], finite_only=False).se,
                         sigma_v_se=mean_se(g["sigma_v"], finite_only=False).se,
                         change=change.mean(), change_se=mean_se(change, finite_only=False).se,
                         drift=g["drift"].mean(),
                         drift_se=mean_se(g["drift"], finite_only=False).se))
    out = pd.DataFrame(rows)
    out["window"] = pd.Categorical(out["window"], ["standard", "late", "last"])
    return out.sort_values(["ratio", "window"], ascending=[False, True]).reset_index(drop=True)


# --------------------------------------------------------------------------------------
# the products
# --------------------------------------------------------------------------------------


def combined(datasets: Sequence[xr.Dataset], study: LimitStudy) -> xr.Dataset:
    """Every run of the study (not the long ones) as one dataset along ``run``: scheme and
    seed as coordinates, the yield point and the cost (the netCDF of the target)."""
    parts = []
    for ds in datasets:
        d = ds.drop_vars(["sigma_c_series", "sigma_v_series", "time"])
        n = d.sizes["run"]
        d = d.assign_coords(scheme=("run", np.array([ds.attrs["scheme"]] * n)),
                            seed=("run", np.full(n, int(ds.attrs["seed"]))))
        d.attrs = {}
        parts.append(d)
    out = xr.concat(parts, dim="run")
    out["seed"].attrs.update(units="1", long_name="sample seed")
    out["scheme"].attrs.update(long_name="time scheme")
    out.attrs.update(_settings(study))
    out.attrs.update(io.provenance())
    out.attrs["sample_files"] = "; ".join(sorted({str(d.attrs["sample_file"]) for d in datasets}))
    return out
