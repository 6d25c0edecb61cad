"""The calibration table, the sensitivity table and its figure (rule calibration_table);
flagged runs are refused unless the config allows them (floedem.runs.flags)."""
import json

from floedem.data import io
from floedem.studies.calibration import calibration_table, summarize
from floedem.runs.flags import Advice
from floedem.plots.calibration import plot_sensitivity
from floedem.workflow.support import job_log

with job_log(snakemake.log[0]) as log:
    p, inp, out = snakemake.params, snakemake.input, snakemake.output
    io.check_inputs(snakemake.input)  # each is as it was made (floedem.data.digests)
    with open(inp.fit) as f:
        fit = json.load(f)
    names = list(dict.fromkeys([*p.variants, p.confirmation]))
    paths = dict(zip(p.variants, inp.variants), **{p.confirmation: inp.confirmation})
    summary = summarize({n: io.open_dataset(paths[n]) for n in names}, p.target, p.overlap_limit,
                        allow_flagged=p.flags["allow"],
                        advice=Advice.from_config(p.flags["timing"], p.flags["stability"]))
    roles = {n: [role for role, members in p.roles.items() if n in members] for n in names}
    roles[p.confirmation].append("confirmation")
    summary.insert(1, "role", summary.variant.map(lambda n: "+".join(roles[n])))
    table = calibration_table(summary, p.roles["scan"], p.confirmation, fit, p.tolerance, p.configured)
    io.write_csv_atomic(table, out.table)
    io.write_csv_atomic(summary, out.sensitivity)
    io.record_inputs(out, snakemake.input)
    plot_sensitivity(summary, p.target, p.overlap_limit, out.figure, p.defaults, p.baseline,
                     p.mu, p.kv)
    c = table[table.role == "confirmation"].iloc[0]
    log(f"root {fit['root']:.6g}, chosen {fit['chosen']:g}: confirmation {c.dev_pure_shear:.3f} "
        f"+- {c.dev_pure_shear_se:.3f} P*/m^2 (std {c.dev_pure_shear_std:.3f}), misfit "
        f"{100 * c.misfit:+.2f}%, meets the tolerance: {bool(c.meets_tolerance)}")
