"""The jobs of the run-time-against-error study and the stability runs, from the workflow's
config (``convergence:``, timed by ``experiments.timing`` with the study's
``timing_override``); used by workflow/rules/benchmarks.smk, where each function taking
``wildcards`` is bound to the config with functools.partial. Built on the programme's
helpers (:mod:`floedem.workflow.programme`)."""

from __future__ import annotations

from ..core import EXPLICIT
from .programme import experiment_job, fmt, timing_row
from ..runs.samples import sample_name


def cases(config: dict) -> list:
    """(kv, ratio, N): every ratio at the sweep's N (the first), the size ratios at the rest."""
    c = config["convergence"]
    main, *others = c["n_disks"]
    out = [(kv, r, main) for kv in c["kv"] for r in c["ratios"]]
    out += [(kv, r, n) for n in others for kv in c["kv"] for r in c["size_ratios"]]
    return out


def case_files(config: dict) -> list:
    return [f"results/benchmarks/convergence/kv{fmt(kv)}_ratio{fmt(r)}_N{n}.nc"
            for kv, r, n in cases(config)]


def sample_file(config: dict, n) -> str:
    c = config["convergence"]
    return f"results/samples/relax/{sample_name(float(c['mu']), int(n), int(c['seed']))}"


def case_sample(config: dict, wildcards) -> str:
    return sample_file(config, wildcards.n)


def case_base(config: dict, wildcards) -> dict:
    """The experiment of one case (floedem.runs.experiment.Experiment fields), before its safety
    factor and margin are varied."""
    c, e_c = config["convergence"], float(config["experiments"]["e_c"])
    t = timing_row(config, wildcards.kv, "convergence")
    job = experiment_job(config, c["mu"], wildcards.kv, float(wildcards.ratio) * e_c, "x",
                         duration=float(t["duration"]), interval=float(t["interval"]),
                         margin=float(c["margin"]), scheme=EXPLICIT)
    del job["safety_factor"]  # the case varies it
    return job


def case_settings(config: dict, wildcards) -> dict:
    """floedem.studies.convergence.CaseSettings of one case: the full sweep at the first N, the size
    grid against its own finest run at the others."""
    c = config["convergence"]
    common = dict(tolerance=float(c["tolerance"]),
                  step_check_windows=tuple(float(w) for w in c["step_check_windows"]))
    if int(wildcards.n) == int(c["n_disks"][0]):
        return dict(safety_factors=tuple(c["safety_factors"]), margins=tuple(c["margins"]),
                    margin_safety_factor=float(c["margin_safety_factor"]),
                    perturbations=tuple(float(x) for x in c["perturbations"]),
                    perturbation_safety_factor=float(c["perturbation_safety_factor"]),
                    bisection_steps=int(c["bisection_steps"]), **common)
    return dict(safety_factors=tuple(c["size_safety_factors"]), **common)


def implicit_section(config: dict) -> dict:
    """``convergence.implicit`` (none: no implicit cases)."""
    return config["convergence"].get("implicit") or {}


def implicit_cases(config: dict) -> list:
    """(kv, ratio, N, solver index): the implicit scheme at every ratio of the sweep's N, once
    per solver setting of ``convergence.implicit.solvers``."""
    c, imp = config["convergence"], implicit_section(config)
    main = c["n_disks"][0]
    return [(kv, r, main, k) for kv in imp.get("kv", []) for r in c["ratios"]
            for k in range(len(imp.get("solvers", [])))]


def implicit_case_files(config: dict) -> list:
    return [f"results/benchmarks/convergence/implicit_kv{fmt(kv)}_ratio{fmt(r)}_N{n}_solver{k}.nc"
            for kv, r, n, k in implicit_cases(config)]


def implicit_reference(config: dict, wildcards) -> str:
    """The explicit case whose reference run an implicit case is measured against."""
    return f"results/benchmarks/convergence/kv{wildcards.kv}_ratio{wildcards.ratio}_N{wildcards.n}.nc"


def implicit_solver(config: dict, k: int) -> tuple:
    """Entry ``k`` of ``convergence.implicit.solvers`` as (solver block, safety factors): a
    ``solver:`` block (floedem.core.SolverSettings) runs the section's ``safety_factors``, an
    entry ``{solver, safety_factors}`` its own grid (the tangentially implicit variant's steps
    lie past the lagged scheme's stability limit)."""
    imp = implicit_section(config)
    entry = imp["solvers"][int(k)]
    if "safety_factors" in entry:
        return dict(entry["solver"]), tuple(float(s) for s in entry["safety_factors"])
    return dict(entry), tuple(float(s) for s in imp["safety_factors"])


def implicit_settings(config: dict, wildcards) -> dict:
    """floedem.studies.convergence.ImplicitSettings of one implicit case: its entry of
    ``convergence.implicit.solvers`` (:func:`implicit_solver`)."""
    c = config["convergence"]
    solver, factors = implicit_solver(config, wildcards.solver)
    # an entry's twins: true, each run's twin at the chaos floor's perturbation
    entry = implicit_section(config)["solvers"][int(wildcards.solver)]
    twin = min(map(float, c["perturbations"]), default=1e-12) if entry.get("twins") else 0.0
    return dict(safety_factors=factors, solver=solver, tolerance=float(c["tolerance"]),
                step_check_windows=tuple(float(w) for w in c["step_check_windows"]),
                twin_perturbation=twin)


def flag_domains(config: dict) -> list:
    """The runs the programme makes, as the flag quality judges them by scheme
    (floedem.studies.flag_quality.in_domain): per scheme variant, kv and solver sweeps
    (``max_sweeps``, 0 for the explicit scheme) of every set, the range of its strain-rate
    ratios e_v / e_c."""
    from ..studies.convergence import variant
    from .programme import experiment

    e_c = float(config["experiments"]["e_c"])
    ranges: dict = {}
    for name, s in config["sets"].items():
        kind = "divergence" if name == "divergence" else "sweep"
        e_v = config["sets"]["divergence"]["e_v"] if kind == "divergence" else \
            config["experiments"]["e_v"]
        for kv in (s["kv"] if isinstance(s["kv"], list) else [s["kv"]]):
            exp = experiment(config, 0.5, kv, e_v[0], "x", kind)
            sweeps = int(exp.solver.max_sweeps) if exp.scheme != EXPLICIT else 0
            key = (variant(exp.scheme, exp.solver.tangential), float(kv), sweeps)
            ratios = [float(e) / e_c for e in e_v] + list(ranges.get(key, ()))
            ranges[key] = (min(ratios), max(ratios))
    return [dict(scheme=k[0], kv=k[1], max_sweeps=k[2], ratios=list(r))
            for k, r in sorted(ranges.items())]


def configured_safety_factors(config: dict) -> dict:
    """kv -> the experiments' safety factor in config (experiments.timing)."""
    return {float(row["kv"]): float(row["safety_factor"])
            for row in config["experiments"]["timing"]}


def blowup_parameters(config: dict) -> dict:
    """Everything the stability runs need: the elastic oscillator of eq. (10) has kn = ks."""
    c = config["convergence"]
    ks = float(config["constants"]["ks"])
    e_c = float(config["experiments"]["e_c"])
    return dict(c["blowup"], kv=[float(kv) for kv in c["kv"]], mu=float(c["mu"]), kn=ks, ks=ks,
                pstar=float(config["constants"]["pstar"]), strain_rate=(e_c, -e_c),
                default_safety_factors=configured_safety_factors(config))
