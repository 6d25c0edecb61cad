"""Elastic blow-up limits per kv, the viscous-plastic phase past its limit and the large-N
runs (rule stability_runs)."""
from floedem.data import io
from floedem.studies import stability
from floedem.workflow.support import job_log

with job_log(snakemake.log[0]) as log:
    p = dict(snakemake.params.blowup)
    io.check_inputs(snakemake.input)  # each is as it was made (floedem.data.digests)
    state = io.read_sample(snakemake.input.sample).state
    common = dict(ks=p["ks"], mu=p["mu"], strain_rate=p["strain_rate"])
    limits, vp, large = [], {}, []
    for kv in p["kv"]:
        limits.append(stability.blowup_limit(
            state, kv, p["scan"], p["bisection_steps"], p["steps"], p["energy_factor"],
            p["reference_safety_factor"], kn=p["kn"], **common))
        vp[kv] = stability.viscous_plastic_trials(state, kv, p["vp_safety_factors"], p["steps"],
                                                  pstar=p["pstar"], **common)
        r = stability.large_n_trial(p["large_n"], kv, p["default_safety_factors"][kv],
                                    p["large_n_steps"], pstar=p["pstar"], **common)
        large.append(r)
        d = limits[-1]
        log(f"kv {kv:g}: exception limit {d['sf_exception']:.4g} (next {d['sf_exception_upper']:.4g}; "
            f"half-radius check alone {d['sf_exception_displacement']:.4g}), energy limit "
            f"{d['sf_energy']:.4g}; N = {r['N']} at {r['safety_factor']:g}: {r['status']}, "
            f"{r['particle_steps_per_s']:.3g} particle-steps/s")
    settings = {k: v for k, v in p.items() if isinstance(v, (int, float))}
    ds = stability.stability_dataset(limits, vp, large, settings)
    ds.attrs["sample_file"] = str(snakemake.input.sample)
    io.write_atomic(ds, snakemake.output[0], inputs=snakemake.input)
