"""Where the explicit scheme breaks, and the safety factors to use
(results/tables/stability.csv; docs/model.md, section 6).

The viscous-plastic force is capped at P* and never pulls, so past its limit the scheme
fails silently (bounded, plausible, wrong). The elastic law with the oscillator of eq. (10)
itself (kn = ks, cn = kv) has no cap: there the limit is found by bisection
(:func:`blowup_limit`) three times: on the kernel's :class:`~floedem.InstabilityError` (its
energy balance, kernel/cpp/Energy.h, or a disk jumping half its radius), on the half-radius
check alone (the kernel's only check before the energy balance), and on the growth of the
kinetic energy, which the unilateral contacts also keep bounded for a while.

:func:`stability_table` sets these limits beside the accuracy limits of the
run-time-against-error study (:mod:`floedem.studies.convergence`), the recommended safety
factors (:func:`recommend`) and how the flags separate the study
(:mod:`floedem.studies.flag_quality`).
"""

from __future__ import annotations

import logging
import math
import time as _time
from typing import Optional, Sequence

import numpy as np
import pandas as pd
import xarray as xr

from .. import _kernel
from ..data import io
from ..runs.checks import CHATTER_THRESHOLD
from ..core import CONSTANTS, ENERGY_TOLERANCE, EXPLICIT, InstabilityError, Phase, State, run_phase, step_limit, time_step
from ..runs.samples import draw_diameters
from ..runs.step_check import STEP_CHECK_CHATTER, STEP_CHECK_THRESHOLD
from .convergence import TOLERANCE, bisect_limit, cases_frame, runs_frame
from .flag_quality import chatter_separation, flag_summary

logger = logging.getLogger(__name__)

# A recommended safety factor keeps its chatter this many times under the threshold, so that
# other samples and orientations at the same setting do not reach it.
RECOMMEND_MARGIN = 10.0


def oscillator_estimates(k: float, c: float, m: float) -> dict:
    """Eq. (10) for the lightest disk (the safety factor's unit), and the limit of two
    touching light disks (reduced mass m/2) as a safety factor."""
    one = _kernel.oscillator_dt(k, c, m)
    return dict(dt_oscillator=one, sf_two_disks=_kernel.oscillator_dt(k, c, 0.5 * m) / one)


def elastic_trial(state: State, kv: float, sf: float, steps_at_unit: int, kn: float, ks: float,
                  mu: float, strain_rate=(0.02, -0.02), margin: float = 0.1,
                  n_intervals: int = 10, energy_tolerance: float = ENERGY_TOLERANCE) -> dict:
    """The elastic phase with the oscillator of eq. (10) (kn, cn = kv) for ``steps_at_unit``
    steps of the oscillator limit (the same physical time for every safety factor), with the
    kernel's energy-balance check at ``energy_tolerance`` (``math.inf``: the half-radius check
    alone). ``energy_residual``: the largest ``energy_residual_max`` of a completed run."""
    dt_limit = step_limit(state, law="elastic", kn=kn, ks=ks, cn=kv, mu=mu)
    duration = steps_at_unit * dt_limit
    phase = Phase(duration=duration, interval=duration / n_intervals, law="elastic", kn=kn,
                  ks=ks, cn=kv, mu=mu, strain_rate=tuple(strain_rate), safety_factor=sf,
                  margin=margin, energy_tolerance=energy_tolerance)
    seen = []

    def watch(info):
        seen.append(float(info["kinetic_energy"]))

    t0 = _time.perf_counter()
    try:
        _, res = run_phase(state.copy(), phase, watch)
        out = dict(status="completed", step=int(res.steps),
                   kinetic_energy=float(res.intervals["kinetic_energy_end"][-1]),
                   energy_residual=float(np.max(res.intervals["energy_residual_max"])), what="")
    except InstabilityError as e:
        out = dict(status="exception", step=int(e.step), kinetic_energy=math.inf,
                   energy_residual=math.nan, what=e.what)
    out.update(safety_factor=float(sf), wall_s=_time.perf_counter() - t0,
               finite_before=int(all(math.isfinite(v) for v in seen)),
               energy_check=int(math.isfinite(energy_tolerance)))
    return out


def blowup_limit(state: State, kv: float, scan: Sequence[float], bisection_steps: int,
                 steps_at_unit: int, energy_factor: float, reference_safety_factor: float,
                 kn: float = CONSTANTS.ks, ks: float = CONSTANTS.ks, mu: float = 0.5,
                 strain_rate=(0.02, -0.02)) -> dict:
    """The elastic-phase limits of the safety factor for one kv by a scan and bisection:
    ``sf_exception`` (the kernel raises InstabilityError, with its default checks: the energy
    balance and the half-radius step), ``sf_exception_displacement`` (the half-radius check
    alone, the kernel's only one before the energy balance) and ``sf_energy`` (without the
    energy balance: the exception, or the kinetic energy at the same physical time above
    ``energy_factor`` times that of the run at ``reference_safety_factor``). Returns the
    limits (lower and upper bounds) and every trial. A run that completes under the energy
    check is bitwise the run without it, so it serves both. Each trial is logged (``logging``,
    INFO)."""
    trials = []
    checked, unchecked = {}, {}

    def trial(sf, tolerance):
        r = elastic_trial(state, kv, sf, steps_at_unit, kn, ks, mu, strain_rate,
                          energy_tolerance=tolerance)
        trials.append(r)
        logger.info(f"elastic kv {kv:g}, safety factor {sf:.4g}"
            f"{'' if math.isfinite(tolerance) else ', no energy check'}: {r['status']} at step "
            f"{r['step']}, kinetic energy {r['kinetic_energy']:.3g} J, largest energy residual "
            f"{r['energy_residual']:.3g}" + (f" ({r['what']})" if r["what"] else ""))
        return r

    def get(sf, check):
        key = round(sf, 12)
        mine, other = (checked, unchecked) if check else (unchecked, checked)
        if key not in mine:
            done = other.get(key)
            same = (done is not None and done["status"] == "completed"
                    and (not check or done["energy_residual"] <= ENERGY_TOLERANCE))
            mine[key] = done if same else trial(sf, ENERGY_TOLERANCE if check else math.inf)
        return mine[key]

    ref = get(reference_safety_factor, False)
    if ref["status"] != "completed":
        raise RuntimeError(f"the elastic reference run at safety factor {reference_safety_factor} is unstable")
    e_ref = max(ref["kinetic_energy"], 1e-300)

    criteria = {
        "exception": lambda sf: get(sf, True)["status"] == "exception",
        "exception_displacement": lambda sf: get(sf, False)["status"] == "exception",
        "energy": lambda sf: (get(sf, False)["status"] == "exception"
                              or get(sf, False)["kinetic_energy"] > energy_factor * e_ref),
    }
    out = dict(kv=float(kv), energy_reference=e_ref)
    grid = sorted(float(s) for s in scan)
    for name, bad in criteria.items():
        first = next((k for k, sf in enumerate(grid) if bad(sf)), None)
        if first is None:
            lo, hi = grid[-1], math.nan
        elif first == 0:
            lo, hi = 0.0, grid[0]
            lo, hi = bisect_limit(lo, hi, bad, bisection_steps)
        else:
            lo, hi = bisect_limit(grid[first - 1], grid[first], bad, bisection_steps)
        out[f"sf_{name}"], out[f"sf_{name}_upper"] = lo, hi
    out["trials"] = sorted(trials, key=lambda r: (r["safety_factor"], r["energy_check"]))
    out["exception_before_nonfinite"] = int(all(t["finite_before"] for t in trials))
    # the largest residual of a run the energy check lets through (at most sf_exception)
    passed = [t["energy_residual"] for t in trials if t["status"] == "completed"
              and t["safety_factor"] <= out["sf_exception"] * (1 + 1e-12)]
    out["energy_residual_stable_max"] = float(max(passed)) if passed else math.nan
    m = float(np.min(state.mass))
    out.update(oscillator_estimates(ks, kv, m))
    return out


def viscous_plastic_trials(state: State, kv: float, safety_factors: Sequence[float],
                           steps_at_unit: int, ks: float = CONSTANTS.ks,
                           pstar: float = CONSTANTS.pstar, mu: float = 0.5,
                           strain_rate=(0.02, -0.02)) -> list:
    """The viscous-plastic phase far past its limit: it must complete with finite output."""
    out = []
    for sf in safety_factors:
        dt_limit = step_limit(state, kv=kv, ks=ks, pstar=pstar, mu=mu)
        duration = steps_at_unit * dt_limit
        phase = Phase(duration=duration, interval=duration / 10, kv=kv, ks=ks, pstar=pstar,
                      mu=mu, strain_rate=tuple(strain_rate), safety_factor=float(sf))
        try:
            _, res = run_phase(state.copy(), phase)
            iv = res.intervals
            finite = all(np.all(np.isfinite(np.asarray(v))) for v in iv.values())
            out.append(dict(safety_factor=float(sf), status="completed", finite=int(finite),
                            chatter=float(np.max(iv["chatter_fraction"]))))
        except InstabilityError:
            out.append(dict(safety_factor=float(sf), status="exception", finite=1, chatter=math.nan))
    return out


def jittered_lattice(n_target: int, seed: int, mean_diameter: float = 0.05,
                     spacing: float = 0.95, jitter: float = 0.2) -> State:
    """A dense polydisperse test system without preparation: eq. (9) diameters on a jittered
    triangular lattice of about ``n_target`` sites (for the large-N stress test)."""
    rng = np.random.default_rng(seed)
    nx = max(4, int(round(math.sqrt(n_target / 0.866))))
    ny = max(4, 2 * int(round(n_target / nx / 2)))
    a = spacing * mean_diameter
    col, row = np.meshgrid(np.arange(nx), np.arange(ny))
    x = np.stack([(col + 0.5 * (row % 2)).ravel() * a, row.ravel() * a * math.sqrt(3) / 2], axis=1)
    x += rng.uniform(-jitter, jitter, x.shape) * a
    cell = np.array([nx * a, ny * a * math.sqrt(3) / 2])
    x -= cell * np.floor(x / cell)
    d = draw_diameters(nx * ny, mean_diameter, rng)
    return State.from_disks(x, 0.5 * d, cell)


def large_n_trial(n: int, kv: float, safety_factor: float, steps: int, seed: int = 1,
                  ks: float = CONSTANTS.ks, pstar: float = CONSTANTS.pstar, mu: float = 0.5,
                  strain_rate=(0.02, -0.02)) -> dict:
    """A short viscous-plastic run of a large system at a given safety factor."""
    state = jittered_lattice(n, seed)
    probe = Phase(duration=1.0, interval=1.0, kv=kv, ks=ks, pstar=pstar, mu=mu,
                  safety_factor=safety_factor)
    dt, _, _, _ = time_step(state, probe)
    duration = steps * dt
    phase = Phase(duration=duration, interval=duration / 4, kv=kv, ks=ks, pstar=pstar, mu=mu,
                  strain_rate=tuple(strain_rate), safety_factor=safety_factor)
    t0 = _time.perf_counter()
    try:
        _, res = run_phase(state, phase)
        finite = all(np.all(np.isfinite(np.asarray(v))) for v in res.intervals.values())
        status = "completed" if finite else "non-finite"
        st = int(res.steps)
    except InstabilityError as e:
        status, st = "exception", int(e.step)
    wall = _time.perf_counter() - t0
    return dict(kv=float(kv), N=state.n, safety_factor=float(safety_factor), status=status,
                steps=st, wall_s=wall, particle_steps_per_s=state.n * st / wall if wall > 0 else math.nan)


def stability_dataset(limits: Sequence[dict], vp: dict, large: Sequence[dict],
                      settings: dict) -> xr.Dataset:
    """The elastic limits per kv, their trials, the viscous-plastic runs past the limit and
    the large-N runs, as one dataset."""
    kvs = [d["kv"] for d in limits]
    scalar = ("sf_exception", "sf_exception_upper", "sf_exception_displacement",
              "sf_exception_displacement_upper", "sf_energy", "sf_energy_upper",
              "dt_oscillator", "sf_two_disks", "energy_reference", "exception_before_nonfinite",
              "energy_residual_stable_max")
    data = {name: xr.Variable(("kv",), np.array([float(d[name]) for d in limits]),
                              {"units": "s" if name.startswith("dt") else ("J" if "energy_ref" in name else "1"),
                               "missing": "allowed"})
            for name in scalar}
    trials = [dict(t, kv=d["kv"]) for d in limits for t in d["trials"]]
    for name in ("kv", "safety_factor", "step", "kinetic_energy", "wall_s", "finite_before",
                 "energy_check", "energy_residual"):
        data[f"trial_{name}"] = xr.Variable(("trial",), np.array([float(t[name]) for t in trials]),
                                            {"missing": "allowed"})
    data["trial_status"] = xr.Variable(("trial",), np.array([t["status"] for t in trials], dtype=str))
    data["trial_what"] = xr.Variable(("trial",), np.array([t["what"] for t in trials], dtype=str))
    vprows = [dict(r, kv=kv) for kv, rows in vp.items() for r in rows]
    for name in ("kv", "safety_factor", "finite", "chatter"):
        data[f"vp_{name}"] = xr.Variable(("vp_trial",), np.array([float(r[name]) for r in vprows]),
                                         {"missing": "allowed"})
    data["vp_status"] = xr.Variable(("vp_trial",), np.array([r["status"] for r in vprows], dtype=str))
    for name in ("kv", "N", "safety_factor", "steps", "wall_s", "particle_steps_per_s"):
        data[f"large_{name}"] = xr.Variable(("large",), np.array([float(r[name]) for r in large]),
                                            {"missing": "allowed"})
    data["large_status"] = xr.Variable(("large",), np.array([r["status"] for r in large], dtype=str))
    ds = xr.Dataset(data, coords={"kv": ("kv", np.array(kvs, dtype=float))})
    ds.attrs.update({k: v for k, v in settings.items() if isinstance(v, (int, float, str))})
    ds.attrs.update(io.provenance())
    return ds


def _finite_or_nan(v):
    v = float(v)
    return v if math.isfinite(v) else math.nan


def recommend(df: pd.DataFrame, kv: float, main_n: int, margin: float,
              chatter_limit: Optional[float] = None, step_limit: Optional[float] = None) -> dict:
    """The fastest safety factor of the sweep grid whose error (:func:`rel_error`: the mean
    stress and sigma1', both relative to the mean stress) is under the tolerance for every
    ratio at the sweep's N, with every smaller grid value under it too (so at or under the
    accuracy limit), whose chatter stays under ``chatter_limit`` (default: the threshold over
    :data:`RECOMMEND_MARGIN`: below the onset, where the failing fraction is still right;
    ``math.inf``: stresses only), which the half-step check does not flag (its change at or
    under ``step_limit``, default :data:`floedem.runs.step_check.STEP_CHECK_THRESHOLD`, or its
    chatter at or under :data:`floedem.runs.step_check.STEP_CHECK_CHATTER`), and
    which every other N's sweep confirms (all of its safety factors up to this one under the
    same limits)."""
    if chatter_limit is None:
        chatter_limit = CHATTER_THRESHOLD / RECOMMEND_MARGIN
    if step_limit is None:
        step_limit = STEP_CHECK_THRESHOLD if math.isfinite(chatter_limit) else math.inf

    def fails(g) -> bool:
        checked = (g.step_check_change > step_limit) & (g.chatter > STEP_CHECK_CHATTER)
        return bool(g.rel_error.max() > TOLERANCE or g.chatter.max() > chatter_limit
                    or checked.any())

    d = df[(df.kv == kv) & (df.kind == "sweep") & (df.neighbour_margin == margin)]
    main = d[d.N == main_n]
    n_ratios = main.ratio.nunique()
    best = dict(sf=math.nan, error=math.nan, chatter=math.nan, step_check=math.nan)
    for sf, g in main.groupby("safety_factor"):
        if g.ratio.nunique() < n_ratios:
            continue
        if fails(g):
            break
        others = d[(d.N != main_n) & (d.safety_factor <= sf * (1 + 1e-12))]
        if len(others) and fails(others):
            break
        every = d[np.isclose(d.safety_factor, sf)]
        best = dict(sf=float(sf), error=float(every.rel_error.max()),
                    chatter=float(every.chatter.max()),
                    step_check=float(every.step_check_change.max()))
    return best


def stability_table(study: xr.Dataset, stab: xr.Dataset, defaults: dict) -> pd.DataFrame:
    """results/tables/stability.csv: per kv, the oscillator estimate, the elastic blow-up
    limits, the accuracy limit (the lowest over the ratios), the recommended safety factor,
    the configured one and its error, and the chatter threshold with how it separates the
    study; ``defaults`` maps kv to the safety factor of config/config.yaml
    (experiments.timing). Every kv's study runs past the limits on purpose: ``flagged`` says
    whether a run at the configured safety factor is flagged, ``n_flagged_runs`` how many of
    the kv's runs are (perturbed runs left out)."""
    df = runs_frame(study, EXPLICIT)  # the explicit scheme's limits (eq. 10)
    cases = cases_frame(study, EXPLICIT)
    main_n = int(study.attrs["main_N"])
    margin = float(study.attrs["neighbour_margin"])
    sep = {**chatter_separation(study),
           **flag_summary(study, "flag", "flag_value", STEP_CHECK_THRESHOLD)}
    rows = []
    for kv in stab["kv"].values:
        kv = float(kv)
        s = stab.sel(kv=kv)
        c = cases[(cases.kv == kv) & (cases.N == main_n)]
        if len(c):
            k = int(np.argmin(c["accuracy_limit"].values))
            acc, acc_hi = float(c["accuracy_limit"].values[k]), float(c["accuracy_limit_upper"].values[k])
            limiting_ratio = float(c["ratio"].values[k])
        else:
            acc = acc_hi = limiting_ratio = math.nan
        vp_sel = ((stab["vp_kv"].values == kv) & (stab["vp_status"].values == "completed")
                  & (stab["vp_finite"].values == 1))
        vp = stab["vp_safety_factor"].values[vp_sel]
        large_sel = stab["large_kv"].values == kv
        fastest = recommend(df, kv, main_n, margin, chatter_limit=math.inf)
        rec = recommend(df, kv, main_n, margin)
        d = float(defaults.get(kv, math.nan))
        at_d = df[(df.kv == kv) & (df.kind != "perturbed") & (df.neighbour_margin == margin)
                  & np.isclose(df.safety_factor, d)]
        rows.append(dict(
            kv=kv,
            dt_oscillator_s=float(s["dt_oscillator"]),
            sf_two_disks=float(s["sf_two_disks"]),
            sf_blowup_exception=float(s["sf_exception"]),
            sf_blowup_exception_upper=_finite_or_nan(s["sf_exception_upper"]),
            sf_blowup_displacement=float(s["sf_exception_displacement"]),
            sf_blowup_displacement_upper=_finite_or_nan(s["sf_exception_displacement_upper"]),
            sf_blowup_energy=float(s["sf_energy"]),
            sf_blowup_energy_upper=_finite_or_nan(s["sf_energy_upper"]),
            exception_before_nonfinite=int(s["exception_before_nonfinite"]),
            energy_residual_stable_max=float(s["energy_residual_stable_max"]),
            energy_tolerance=ENERGY_TOLERANCE,
            vp_largest_sf_completed=float(vp.max()) if vp.size else math.nan,
            sf_accuracy=acc, sf_accuracy_upper=acc_hi, limiting_ratio=limiting_ratio,
            sf_fastest_stress_only=fastest["sf"], error_at_fastest=fastest["error"],
            chatter_at_fastest=fastest["chatter"],
            sf_recommended=rec["sf"], error_at_recommended=rec["error"],
            chatter_at_recommended=rec["chatter"], step_check_at_recommended=rec["step_check"],
            sf_config=d,
            error_at_config=float(at_d.rel_error.max()) if len(at_d) else math.nan,
            error_mean_at_config=float(at_d.rel_error_mean.max()) if len(at_d) else math.nan,
            error_dev_at_config=float(at_d.rel_error_dev.max()) if len(at_d) else math.nan,
            chatter_at_config=float(at_d.chatter.max()) if len(at_d) else math.nan,
            flagged=bool(at_d.flagged.any()),
            n_flagged_runs=int(df[(df.kv == kv) & (df.kind != "perturbed")].flagged.sum()),
            step_check_at_config=float(at_d.step_check_change.max()) if len(at_d) else math.nan,
            large_n=int(stab["large_N"].values[large_sel].max()) if large_sel.any() else 0,
            large_n_status="/".join(sorted(set(stab["large_status"].values[large_sel].tolist()))),
            **sep,
        ))
    return pd.DataFrame(rows)
