"""Campaigns: a user's own sets of experiments as data (``config/campaigns/<name>.yaml``, the
``campaign:`` section of a config; docs/running.md, "Your own campaign"): the meaning of that
section, checked before the first job (:func:`check_campaign`), and the files, inputs and
params of the campaign rules (``workflow/rules/campaigns.smk``), all under
``results/campaigns/<name>/``.

A set gives mu and kv (one of them may be a list: the set's curves), N (``n_disks``; with
``doubled`` also twice N, the size check), the floe-size distribution (``sizes``,
:mod:`floedem.runs.sizes`), the preparation's density (``stop_pressure``), the strain-rate
ratios e_v / e_c, the read-out times (``times``: one curve per time, as the divergence set
has), orientations and seeds, its own ``timing`` over its kvs' rows (safety factor, scheme,
solver, as the programme's ``sets.divergence.timing``), and an optional ``role``
(:data:`ROLES`) by which claims and figures find it. Everything else is the config's: the
preparation, e_c, the margin, the flag policy and the timing rows, to which the campaign's
own ``timing`` rows are added (one replaces the programme's row of its kv). A kv with no row
takes the row of the nearest configured kv in log kv (:func:`nearest_row`; the larger kv on
a tie): a shorter duration and the smaller step of the larger kv are the safe side.

Every file's name carries what makes it differ: the preparation's tag (the distribution and
the density, :func:`CampaignSet.tag`), mu, kv, N, the cell (normal or doubled), the seed, the
rate and the orientation; two sets that name one file name the same job or are refused.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Mapping, Optional

from ..runs.samples import Preparation, compaction_friction, source_keys
from ..runs.sizes import SizeDistribution
from . import programme
from .memory import check_cell
from .programme import configured_row, distinct_names, fmt

# a set's role (the paper's sets' names) and the coordinate its curves differ in
ROLE_KEYS = {"friction": "mu", "damping": "kv", "divergence": "time", "size_check": "size"}
ROLES = tuple(ROLE_KEYS)
SIZE_FIELDS = {"distribution": "size_distribution", "ratio": "size_ratio",
               "alpha": "size_alpha", "sigma": "size_sigma"}


@dataclass(frozen=True)
class CampaignSet:
    """One set of a campaign, its defaults filled in from the config."""

    name: str
    role: Optional[str]
    mu: tuple
    kv: tuple
    n_disks: int
    doubled: bool
    sizes: SizeDistribution
    stop_pressure: float
    ratios: tuple
    times: tuple
    orientations: tuple
    seeds: tuple
    timing: Mapping = field(default_factory=dict)  # the set's own over its kvs' rows

    @property
    def curve_key(self) -> str:
        """What tells the set's curves apart: its role's (:data:`ROLE_KEYS`) where it has
        one; else the cell (doubled), the read-out time, mu or kv (the one given as a list of
        several; mu for a single curve)."""
        if self.role:
            return ROLE_KEYS[self.role]
        if self.doubled:
            return "size"
        if self.times:
            return "time"
        return "kv" if len(self.kv) > 1 else "mu"

    @property
    def tag(self) -> str:
        """The preparation in file names: the distribution and the density,
        ``eq9-sp0.0399``, ``pl2.5r5-sp0.0399``."""
        return f"{self.sizes.tag()}-sp{fmt(self.stop_pressure)}"

    def preparation_changes(self) -> dict:
        """The set's changes to the config's preparation."""
        return {"stop_pressure": self.stop_pressure, "size_distribution": self.sizes.kind,
                "size_ratio": self.sizes.ratio, "size_alpha": self.sizes.alpha,
                "size_sigma": self.sizes.sigma}

    def cells(self) -> list:
        """(N, size) of every cell the set runs."""
        cells = [(self.n_disks, "normal")]
        return cells + [(2 * self.n_disks, "doubled")] if self.doubled else cells


def section(config: dict) -> dict:
    """The config's ``campaign:`` section; ``ValueError`` saying how to give one."""
    if "campaign" not in config:
        raise ValueError("no campaign in the config: give one, snakemake -j2 campaign "
                         "--configfile config/campaigns/<name>.yaml (docs/running.md)")
    return config["campaign"]


def name(config: dict) -> str:
    return section(config)["name"]


def root(config: dict) -> str:
    return f"results/campaigns/{name(config)}"


def campaign_sets(config: dict) -> list:
    """The campaign's sets, the config's values where a set gives none."""
    prep = config["preparation"]
    e_c = float(config["experiments"]["e_c"])
    out = []
    for s in section(config)["sets"]:
        sizes = s.get("sizes", {})
        out.append(CampaignSet(
            name=s["name"], role=s.get("role"), mu=_tuple(s["mu"]), kv=_tuple(s["kv"]),
            n_disks=int(s.get("n_disks", prep["n_disks"])), doubled=bool(s.get("doubled", False)),
            sizes=SizeDistribution(**{("kind" if k == "distribution" else k): v
                                      for k, v in sizes.items()}),
            stop_pressure=float(s.get("stop_pressure", prep.get(
                "stop_pressure", Preparation.stop_pressure))),
            ratios=tuple(float(r) for r in s.get(
                "ratios", [float(e) / e_c for e in config["experiments"]["e_v"]])),
            times=tuple(float(t) for t in s.get("times", ())),
            orientations=tuple(s.get("orientations", config["experiments"]["orientations"])),
            seeds=tuple(int(k) for k in s.get("seeds", config["samples"]["seeds"])),
            timing=dict(s.get("timing", {}))))
    return out


def _tuple(v) -> tuple:
    return tuple(programme.floats(v))


def programme_sets(config: dict) -> list:
    """The paper's programme as a campaign's sets (``sets:``, each with its role, its name):
    what each varies, at the preparation of ``preparation:``. The programme keeps its own
    rules and file layout (``results/samples``, ``results/experiments``,
    ``results/yield_curves``); claims and figures find its sets by these roles."""
    e_c = float(config["experiments"]["e_c"])
    sweep = tuple(float(e) / e_c for e in config["experiments"]["e_v"])
    sets, prep = config["sets"], config["preparation"]
    common = dict(n_disks=int(prep["n_disks"]), sizes=SizeDistribution(),
                  stop_pressure=float(prep.get("stop_pressure", Preparation.stop_pressure)),
                  orientations=tuple(config["experiments"]["orientations"]),
                  seeds=tuple(int(k) for k in config["samples"]["seeds"]))
    div = sets["divergence"]
    return [CampaignSet(name=r, role=r, mu=_tuple(sets[r]["mu"]), kv=_tuple(sets[r]["kv"]),
                        doubled=r == "size_check",
                        ratios=sweep + (tuple(float(e) / e_c for e in div["e_v"])
                                        if r == "divergence" else ()),
                        times=tuple(float(t) for t in div["times"]) if r == "divergence" else (),
                        **common)
            for r in ROLES]


def role_curves(sets: list, curve_file) -> dict:
    """role -> the yield-curve file (``curve_file(name)``) of the set with that role."""
    return {s.role: curve_file(s.name) for s in sets if s.role}


def find_set(config: dict, set_name: str) -> CampaignSet:
    return next(s for s in campaign_sets(config) if s.name == set_name)


# --------------------------------------------------------------------------------------
# timing
# --------------------------------------------------------------------------------------

def timing_rows(config: dict) -> list:
    """Every timing row a campaign's experiments use: the programme's
    (``experiments.timing``) with the campaign's own ``timing`` rows over them, and for a kv
    of a set with neither, a copy of :func:`nearest_row` at that kv."""
    own = config["campaign"].get("timing", [])
    rows = {float(r["kv"]): r for r in config["experiments"]["timing"]}
    rows.update({float(r["kv"]): r for r in own})
    configured = dict(rows)
    for s in campaign_sets(config):
        for kv in s.kv:
            if kv not in rows:
                rows[kv] = {**nearest_row(configured, kv), "kv": kv}
    return [rows[kv] for kv in sorted(rows)]


def nearest_row(rows: dict, kv: float) -> dict:
    """The row (of kv -> row) whose kv is nearest ``kv`` in log kv; the larger on a tie."""
    return rows[min(rows, key=lambda k: (abs(math.log(k / kv)), -k))]


def campaign_config(config: dict, s: Optional[CampaignSet] = None) -> dict:
    """The config the programme's helpers see for a campaign's jobs: its timing rows
    (:func:`timing_rows`) as ``experiments.timing``; with a set ``s``, its own ``timing`` over
    each row (:func:`floedem.workflow.programme.over_row`)."""
    rows = timing_rows(config)
    if s is not None and s.timing:
        rows = [programme.over_row(r, s.timing) for r in rows]
    return {**config, "experiments": {**config["experiments"], "timing": rows}}


def job_set(config: dict, wildcards) -> CampaignSet:
    """The first set that runs the experiment of ``wildcards`` (sets that share an experiment
    time it alike: :func:`_check_files`)."""
    e_c = float(config["experiments"]["e_c"])
    mu, kv, ev = float(wildcards.mu), float(wildcards.kv), float(wildcards.ev)
    for s in campaign_sets(config):
        if (s.tag == wildcards.prep and mu in s.mu and kv in s.kv and wildcards.o in s.orientations
                and (int(wildcards.n), wildcards.size) in s.cells()
                and int(wildcards.seed) in s.seeds
                and any(math.isclose(r * e_c, ev, rel_tol=1e-9, abs_tol=1e-12) for r in s.ratios)):
            return s
    raise ValueError(f"no set of the campaign runs {wildcards.prep}, mu {mu:g}, kv {kv:g}, "
                     f"N {wildcards.n} ({wildcards.size}), seed {wildcards.seed}, e_v {ev:g}, "
                     f"{wildcards.o}")


# --------------------------------------------------------------------------------------
# files
# --------------------------------------------------------------------------------------

def sample_path(config: dict, s: CampaignSet, stage: str, mu, n) -> list:
    seeds = s.seeds
    r = root(config)
    if stage == "fill":
        return [f"{r}/samples/fill/{s.tag}_N{n}_seed{k}.nc" for k in seeds]
    return [f"{r}/samples/{stage}/{s.tag}_mu{fmt(mu)}_N{n}_seed{k}.nc" for k in seeds]


def run_dir(config: dict, tag: str, mu, kv, n, size: str, seed) -> str:
    return (f"{root(config)}/experiments/{tag}_mu{fmt(mu)}_kv{fmt(kv)}_N{n}_{size}"
            f"_seed{seed}")


def set_experiments(config: dict, s: CampaignSet, mu=None, kv=None, ratios=None,
                    cells=None) -> list:
    """Every experiment file of a set; with ``mu``, ``kv``, ``ratios`` or ``cells`` those
    only (a list of each)."""
    e_c = float(config["experiments"]["e_c"])
    return [f"{run_dir(config, s.tag, m, k, n, size, seed)}/ev{fmt(r * e_c)}_{o}.nc"
            for m in (mu or s.mu) for k in (kv or s.kv) for n, size in (cells or s.cells())
            for seed in s.seeds for r in (ratios or s.ratios) for o in s.orientations]


def set_samples(config: dict, s: CampaignSet) -> list:
    """The relaxed samples of a set."""
    return [p for mu in s.mu for n, _ in s.cells() for p in sample_path(config, s, "relax", mu, n)]


def curve_file(config: dict, set_name: str) -> str:
    return f"{root(config)}/yield_curves/{set_name}.nc"


def figure_file(config: dict, figure: str) -> str:
    return f"{root(config)}/figures/{figure}.png"


OVERLAY = "all_sets"


def products(config: dict) -> list:
    """What ``snakemake campaign`` makes: the yield curves of every set, the fits, a figure
    per set and one of them all; with ``campaign.atlas`` the yield atlas and its figure, with
    ``campaign.concentration`` the strength against concentration (:func:`concentration_files`)."""
    sets = [s.name for s in campaign_sets(config)]
    atlas = ([atlas_file(config), atlas_file(config).replace(".nc", ".png")]
             if config["campaign"].get("atlas") else [])
    series = (list(concentration_files(config).values())
              if config["campaign"].get("concentration") else [])
    return ([curve_file(config, s) for s in sets] + [f"{root(config)}/fits.csv"]
            + [figure_file(config, f) for f in (*sets, OVERLAY)] + atlas + series)


def atlas_file(config: dict) -> str:
    return f"{root(config)}/yield_atlas.nc"


def atlas_sets(config: dict) -> list:
    """The sets in the atlas: ``campaign.atlas``'s names, or every set with ``true``."""
    atlas = config["campaign"].get("atlas")
    sets = campaign_sets(config)
    return sets if atlas is True else [s for s in sets if s.name in (atlas or [])]


# the strength against concentration (floedem.analysis.concentration): its points' ratios
CONCENTRATION_RATIOS = (1.0, -1.0)


def concentration_files(config: dict) -> dict:
    r = root(config)
    return dict(densities=f"{r}/concentration.csv", fits=f"{r}/concentration_fit.csv",
                figure=f"{r}/concentration.png")


def concentration_sets(config: dict) -> list:
    """The sets of ``campaign.concentration``, one density each, in their order there."""
    by_name = {s.name: s for s in campaign_sets(config)}
    return [by_name[n] for n in config["campaign"]["concentration"]["sets"]]


def concentration_inputs(config: dict, wildcards=None) -> dict:
    """set name -> its experiments at the series' mu and kv, normal cell, e_v = +-e_c."""
    c = config["campaign"]["concentration"]
    return {s.name: set_experiments(config, s, mu=[float(c["mu"])], kv=[float(c["kv"])],
                                    ratios=list(CONCENTRATION_RATIOS),
                                    cells=[(s.n_disks, "normal")])
            for s in concentration_sets(config)}


def concentration_params(config: dict) -> dict:
    c = config["campaign"]["concentration"]
    return dict(mu=float(c["mu"]), kv=float(c["kv"]),
                stop_pressure={s.name: s.stop_pressure for s in concentration_sets(config)})


# --------------------------------------------------------------------------------------
# the rules' inputs and params (wildcards: campaign, prep, mu, cmu, kv, n, size, seed, ev, o,
# cset)
# --------------------------------------------------------------------------------------

def _by_tag(config: dict) -> dict:
    return {s.tag: s for s in campaign_sets(config)}


def preparation(config: dict, tag: str, n) -> Preparation:
    s = _by_tag(config)[tag]
    return programme.preparation(config, n_disks=int(n), **s.preparation_changes())


def stage_parameters(config: dict, stage: str, wildcards) -> dict:
    """A stage's preparation parameters (:func:`floedem.workflow.programme.stage_preparation`)
    with the set's distribution and density."""
    prep = preparation(config, wildcards.prep, wildcards.n)
    return {k: getattr(prep, k) for k in source_keys(stage, prep)}


def compacted_sample(config: dict, wildcards) -> str:
    cmu = compaction_friction(preparation(config, wildcards.prep, wildcards.n), float(wildcards.mu))
    return (f"{root(config)}/samples/compact/{wildcards.prep}_mu{fmt(cmu)}_N{wildcards.n}"
            f"_seed{wildcards.seed}.nc")


def experiment_job(config: dict, wildcards) -> list:
    """One experiment's params (a list of one run, as run_experiments.py takes)."""
    return [programme.experiment_job(campaign_config(config, job_set(config, wildcards)),
                                     wildcards.mu, wildcards.kv, float(wildcards.ev),
                                     wildcards.o, size=wildcards.size)]


def aggregate_inputs(config: dict, wildcards) -> list:
    return set_experiments(config, find_set(config, wildcards.cset))


def curve_key(config: dict, wildcards) -> str:
    return find_set(config, wildcards.cset).curve_key


def aggregate_times(config: dict, wildcards):
    s = find_set(config, wildcards.cset)
    return list(s.times) if s.times else None


def flag_policy(config: dict) -> dict:
    return programme.flag_policy(campaign_config(config))


def fits_inputs(config: dict, wildcards=None) -> dict:
    sets = campaign_sets(config)
    inputs = {s.name: curve_file(config, s.name) for s in sets}
    inputs.update({f"samples_{s.name}": set_samples(config, s) for s in sets})
    return inputs


def set_table(config: dict) -> list:
    """What the fits table says of each set: its role, distribution and density, and whether
    the atlas holds its curves."""
    atlas = {s.name for s in atlas_sets(config)}
    return [dict(set=s.name, role=s.role or "", size_distribution=s.sizes.tag(),
                 stop_pressure=s.stop_pressure, n_samples_configured=len(s.seeds),
                 in_atlas=s.name in atlas)
            for s in campaign_sets(config)]


def set_names(config: dict) -> list:
    return [s.name for s in campaign_sets(config)]


# --------------------------------------------------------------------------------------
# the check
# --------------------------------------------------------------------------------------

def check_campaign(config: dict, memory_mb: Optional[float] = None) -> None:
    """``ValueError`` naming the first key of ``campaign`` whose value makes no sense: sets
    and roles each once, what tells curves apart, values that name one file, each set's
    preparation, its cells' memory, its timing rows and read-out times."""
    sets = campaign_sets(config)
    raw = config["campaign"]["sets"]
    for k, s in enumerate(sets):
        key = f"campaign.sets[{k}]"
        if s.name in [t.name for t in sets[:k]]:
            raise ValueError(f"{key}.name = {s.name!r} repeats an earlier set's name")
        if s.name == OVERLAY:
            raise ValueError(f"{key}.name = {s.name!r} is the name of the figure of all sets: "
                             f"choose another")
        if s.role and s.role in [t.role for t in sets[:k]]:
            raise ValueError(f"{key}.role = {s.role!r} is an earlier set's role: one set per role")
        several = [f for f in ("mu", "kv") if len(getattr(s, f)) > 1]
        if len(several) > 1 or (several and (s.doubled or s.times)):
            why = "the doubled cell" if s.doubled else "read-out times" if s.times else "both"
            raise ValueError(f"{key}.{several[-1]} = {raw[k][several[-1]]!r}: a set's curves "
                             f"differ in one thing, and this set has {why}: split it into sets")
        _check_role(s, key, raw[k])
        if s.doubled and s.times:
            raise ValueError(f"{key}.times = {list(s.times)!r}: a doubled set's curves are the "
                             f"two cells; read the times in a set of its own")
        e_c = float(config["experiments"]["e_c"])
        for f, values, fn in (("mu", s.mu, fmt), ("kv", s.kv, fmt), ("times", s.times, fmt),
                              ("ratios", s.ratios, lambda r: fmt(r * e_c))):
            distinct_names(f"{key}.{f}", list(values), fn)
        try:
            prep = Preparation.from_config(programme.preparation_config(
                config, n_disks=s.n_disks, **s.preparation_changes()))
        except ValueError as e:
            raise ValueError(f"{key}: {e}") from None
        for n, size in s.cells():
            what = f"{key}.n_disks = {s.n_disks!r}" + (" (its doubled cell)" if size == "doubled"
                                                      else "")
            check_cell(n, what, memory_mb)
        _check_set_timing(config, s, key, prep)
    _check_files(config, sets)
    atlas = config["campaign"].get("atlas")
    if atlas:
        _check_names(sets, atlas if atlas is not True else [], "campaign.atlas")
        names = {s.name for s in atlas_sets(config)}
        _check_atlas([(k, s) for k, s in enumerate(sets) if s.name in names])
    if config["campaign"].get("concentration"):
        _check_concentration(config, sets)


def _check_names(sets: list, names: list, key: str) -> None:
    known = [s.name for s in sets]
    for k, n in enumerate(names):
        if n not in known:
            raise ValueError(f"{key}[{k}] = {n!r} is no set of the campaign (its sets: {known})")
        if n in names[:k]:
            raise ValueError(f"{key}[{k}] = {n!r} repeats an earlier name")


def _check_concentration(config: dict, sets: list) -> None:
    """The series: four or more sets of one floe-size distribution and N, each running the
    series' mu and kv at e_v = +-e_c, each at its own density (stop_pressure)."""
    c, key = config["campaign"]["concentration"], "campaign.concentration"
    _check_names(sets, list(c["sets"]), f"{key}.sets")
    series = concentration_sets(config)
    mu, kv = float(c["mu"]), float(c["kv"])
    for k, s in enumerate(series):
        what = f"{key}.sets[{k}] ({s.name!r})"
        if mu not in s.mu or kv not in s.kv:
            raise ValueError(f"{what} runs mu {list(s.mu)}, kv {list(s.kv)}: not the series' "
                             f"mu = {mu:g}, kv = {kv:g}")
        missing = [r for r in CONCENTRATION_RATIOS if not any(math.isclose(r, q) for q in s.ratios)]
        if missing:
            raise ValueError(f"{what} has no ratio {missing}: the series needs the isotropic "
                             f"(1) and pure-shear (-1) points")
        if s.times:
            raise ValueError(f"{what} has read-out times: a density's points are the sweep's")
        first = series[0]
        if (s.sizes, s.n_disks) != (first.sizes, first.n_disks):
            raise ValueError(f"{what}: sizes {s.sizes.tag()}, N = {s.n_disks}, against "
                             f"{first.sizes.tag()}, N = {first.n_disks} of {first.name!r}: the "
                             f"series varies the density alone")
        if s.stop_pressure in [t.stop_pressure for t in series[:k]]:
            raise ValueError(f"{what}: stop_pressure {s.stop_pressure:g} is an earlier set's: "
                             f"one density a set")
    if len(series) < 4:
        raise ValueError(f"{key}.sets has {len(series)} densities: the fit needs four or more")


def _check_atlas(sets: list) -> None:
    """An atlas's curves (``sets``: its (index, set) pairs): each (mu, kv) once, one curve
    each (no read-out times, no doubled cell)."""
    seen = {}
    for k, s in sets:
        if s.doubled or s.times:
            raise ValueError(f"campaign.atlas: campaign.sets[{k}] ({s.name!r}) has "
                             f"{'the doubled cell' if s.doubled else 'read-out times'}: an "
                             f"atlas holds one curve per (mu, kv)")
        for mu in s.mu:
            for kv in s.kv:
                if (mu, kv) in seen:
                    raise ValueError(f"campaign.atlas: campaign.sets[{k}] ({s.name!r}) runs mu = "
                                     f"{mu:g}, kv = {kv:g} as campaign.sets[{seen[mu, kv]}] does: "
                                     f"an atlas holds one curve per (mu, kv)")
                seen[mu, kv] = k


def _check_role(s: CampaignSet, key: str, raw: dict) -> None:
    """A role's set has what its curves differ in: the divergence set read-out times, the
    size check the doubled cell; the friction set one kv, the damping set one mu."""
    fixed = {"friction": "kv", "damping": "mu", "divergence": "mu", "size_check": "mu"}
    if s.role == "divergence" and not s.times:
        raise ValueError(f"{key}.role = 'divergence' needs the read-out times ({key}.times), "
                         f"its curves")
    if s.role == "size_check" and not s.doubled:
        raise ValueError(f"{key}.role = 'size_check' needs the doubled cell ({key}.doubled: "
                         f"true), its second curve")
    if s.role and len(getattr(s, fixed[s.role])) > 1:
        f = fixed[s.role]
        raise ValueError(f"{key}.{f} = {raw[f]!r}: a {s.role} set's curves differ in "
                         f"{ROLE_KEYS[s.role]}, so it has one {f}: split it into sets")
    if s.role in ("divergence", "size_check") and len(s.kv) > 1:
        raise ValueError(f"{key}.kv = {raw['kv']!r}: a {s.role} set has one kv")


def _check_set_timing(config: dict, s: CampaignSet, key: str, prep: Preparation) -> None:
    """Every kv's row (the campaign's own rows checked as the programme's, the step for the
    set's smallest disk) and every read-out time at an interval end."""
    own = config["campaign"].get("timing", [])
    programme._timing_rows(own, "campaign.timing")
    rows = {float(r["kv"]): r for r in timing_rows(config)}
    d_min, _ = prep.sizes.bounds(prep.mean_diameter)
    constants = {**config["constants"], "mean_diameter": d_min * math.sqrt(2.0)}
    for k, kv in enumerate(s.kv):
        row = configured_row(rows, kv, f"{key}.kv[{k}]", "the campaign's timing")
        programme._check_scheme(row, f"{key}.kv[{k}] (its timing row)", constants)
        if s.timing:
            row = programme.over_row(row, s.timing)
            programme._check_scheme(row, f"{key}.timing", constants)
        for j, t in enumerate(s.times):
            programme._check_interval_end(t, row, f"{key}.times[{j}]", f"{key}.kv")


def _check_files(config: dict, sets: list) -> None:
    """Two sets that name one sample must prepare it alike, one preparation tag names one
    preparation (its values apart by more than a file name's digits), and two sets that name
    one experiment must time it alike (their own ``timing``)."""
    seen = {}
    for k, s in enumerate(sets):
        prior = seen.setdefault(s.tag, (k, s))
        if prior[1].preparation_changes() != s.preparation_changes():
            raise ValueError(f"campaign.sets[{k}] ({s.name!r}) names its samples {s.tag!r} as "
                             f"campaign.sets[{prior[0]}] ({prior[1].name!r}) does, with another "
                             f"preparation: give their stop_pressure or sizes apart by more "
                             f"than the file name's 6 significant digits")
    if not any(s.timing for s in sets):
        return
    runs = {}
    for k, s in enumerate(sets):
        for path in set_experiments(config, s):
            j, other = runs.setdefault(path, (k, s))
            if other.timing != s.timing:
                raise ValueError(f"campaign.sets[{k}] ({s.name!r}) runs {path} as "
                                 f"campaign.sets[{j}] ({other.name!r}) does, with another "
                                 f"timing: give the two sets the same timing or no run in common")
