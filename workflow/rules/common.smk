# The programme as file lists and the parameters each job needs: the functions of
# floedem.workflow (programme, products), bound to this config.
from functools import partial

from floedem.workflow import products, programme
from floedem.workflow.support import code_hash

# Code versions as params: a job reruns when the kernel or the modules it runs change.
KERNEL = code_hash("core")
SAMPLES_CODE = code_hash("core", "data.io", "data.digests", "data.variables", "runs.samples", "runs.sizes")
EXPERIMENT_CODE = code_hash("core", "data.io", "data.digests", "data.variables", "runs.experiment", "runs.checks", "runs.step_check",
                            "runs.stress_error", "runs.flags")
CALIBRATION_CODE = code_hash("core", "data.io", "data.digests", "data.variables", "runs.samples", "runs.experiment", "runs.checks",
                             "runs.step_check", "runs.stress_error", "analysis", "studies.calibration", "runs.flags")
CALIBRATION_TABLE_CODE = code_hash("studies.calibration", "plots", "runs.flags", "core.numbers")
ANALYSIS_CODE = code_hash("analysis", "data.io", "data.digests", "data.variables", "plots", "runs.experiment", "runs.flags", "core.numbers")
CLAIMS_CODE = code_hash("analysis", "data.io", "data.digests", "data.paper", "claims", "runs.experiment", "runs.flags", "core.numbers")
FLAGS_CODE = code_hash("runs.flags", "data.io", "data.digests", "runs.checks", "core.numbers")

wildcard_constraints:
    mu=r"[0-9.]+",
    cmu=r"[0-9.]+",
    kv=r"[0-9.]+",
    n=r"\d+",
    seed=r"\d+",
    stage=r"fill|compact|relax",
    ev=r"-?[0-9.]+",
    o=r"x|y",
    set=r"friction|damping|divergence|size_check",


# The config-to-job helpers live in floedem.workflow.programme, bound to this config here.
fmt = programme.fmt
n_disks = partial(programme.n_disks, config)
preparation_config = partial(programme.preparation_config, config)
fill_parameters = partial(programme.stage_preparation, config, "fill")
compact_parameters = partial(programme.stage_preparation, config, "compact")
relax_parameters = partial(programme.stage_preparation, config, "relax")
sample_path = partial(programme.sample_path, config)
compacted_sample = partial(programme.compacted_sample, config)
flag_policy = partial(programme.flag_policy, config)
set_kvs = partial(programme.set_kvs, config)


def set_flag_policy(wildcards):
    """The flag policy of one set's product: the advice for its own kvs alone."""
    return flag_policy(set_kvs(wildcards.set))


def figure_flag_policy(wildcards):
    """The flag policy of one figure: the advice for the kvs of the sets it draws."""
    return flag_policy([kv for name in FIGURES[wildcards.figure].sets for kv in set_kvs(name)])


rates = partial(programme.rates, config)
run_files = partial(programme.run_files, config)
experiment_parameters = partial(programme.experiment_job, config)
sweep_runs = partial(programme.experiment_runs, config, "sweep")
job_threads = partial(programme.job_threads, config)
divergence_runs = partial(programme.experiment_runs, config, "divergence")
set_experiments = partial(programme.set_experiments, config)
figure1_sample = partial(programme.figure1_sample, config)
figure1_run = partial(programme.figure1_run, config)


SETS = products.SETS
FIGURES = products.FIGURES  # the figure table (floedem.workflow.figures)
FIGURE_SETS = products.FIGURE_SETS
final_products = products.final_products
curves = products.curves
figure_caption = products.figure_caption
aggregate_curve_key = products.aggregate_curve_key
all_experiments = partial(products.all_experiments, config)
figure_inputs = partial(products.figure_inputs, config)
aggregate_inputs = partial(products.aggregate_inputs, config)
aggregate_times = partial(products.aggregate_times, config)
claims_inputs = partial(products.claims_inputs, config)
drift_runs = partial(products.drift_runs, config)
claims_tolerances = partial(products.claims_tolerances, config)
strong_products = partial(products.strong_products, config)
strong_set_inputs = partial(products.strong_set_inputs, config)
strong_claims_inputs = partial(products.strong_claims_inputs, config)
STRONG_DIR = products.strong_dir(config)

calibration_scan = partial(programme.calibration_scan, config)
calibration_defaults = partial(programme.calibration_defaults, config)
calibration_variants = partial(programme.calibration_variants, config)
calibration_roles = partial(programme.calibration_roles, config)
calibration_variant = partial(programme.calibration_variant, config)
calibration_defaults_values = partial(programme.calibration_defaults_values, config)
calibration_experiment = partial(programme.calibration_experiment, config)
calibration_confirmation = partial(products.calibration_confirmation, checkpoints)
calibration_table_inputs = partial(products.calibration_table_inputs, config, checkpoints)
