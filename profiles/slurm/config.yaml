# Snakemake profile for running floedem on a SLURM cluster through
# Snakemake's own SLURM executor (snakemake-executor-plugin-slurm, pinned in
# requirements.lock). From the repository root, on the cluster's login node:
#
#   snakemake --profile profiles/slurm
#
# Fill in (uncomment) slurm_account and slurm_partition below if your cluster
# requires them; without them the plugin guesses the account from your recent
# jobs (sacct) and uses the cluster's default partition.
#
# Keys are Snakemake command-line options; a command-line option replaces
# the value given here (for default-resources/set-resources: the whole mapping).

executor: slurm
# at most this many SLURM jobs queued or running at once
jobs: 100
# shared file systems can be slow to show a job's outputs on the login node
latency-wait: 60
# a job killed by SLURM (time limit, node failure) leaves an "incomplete"
# mark; rerun such jobs instead of stopping
rerun-incomplete: true
printshellcmds: true

default-resources:
  # wall-time limit in minutes (sbatch -t); SLURM kills the job after it
  runtime: 60
  # memory per job in MB (sbatch --mem)
  mem_mb: 2000
  # CPUs per job (sbatch --cpus-per-task): the rule's threads
  cpus_per_task: threads
  # ---- cluster-specific: fill in ----
  # slurm_account: "YOUR_ACCOUNT"      # sbatch -A
  # slurm_partition: "YOUR_PARTITION"  # sbatch -p

# Short experiment jobs are grouped (the rules carry `group: "experiments"`):
# up to this many connected components of the group go into one SLURM job.
# Within a group job they run side by side on the job's CPUs; the job asks for
# the sum of their cpus_per_task/mem_mb and the sum of the runtimes of the
# rows that must run one after another. Set `cores:` to bound a group job's
# width (and every rule's threads), e.g. to the cores of one node.
group-components:
  experiments: 8
# cores: 32

# Per-rule resources. PLACEHOLDERS: to be derived from the measured
# benchmark files (benchmarks/**.tsv: s = wall seconds, max_rss = MB), e.g.
# runtime = 2-3x the largest s, mem_mb = 1.5x the largest max_rss.
# Names: the workflow's rules now are prepare_fill, prepare_compact,
# prepare_relax, calibration_variant, calibrate, run_sweep, run_divergence
# (both group "experiments"), run_snapshot, aggregate, fig1,
# yield_curve_figure, tables; "run_experiments" and "figures" below stand for
# the experiment and figure rules. Entries for rules that do not exist are
# ignored.
set-resources:
  prepare_fill:
    runtime: 30
    mem_mb: 2000
    cpus_per_task: 1
  prepare_compact:
    runtime: 60
    mem_mb: 2000
    cpus_per_task: 1
  prepare_relax:
    runtime: 60
    mem_mb: 2000
    cpus_per_task: 1
  run_experiments:
    runtime: 30
    mem_mb: 2000
    cpus_per_task: 1
  aggregate:
    runtime: 15
    mem_mb: 4000
    cpus_per_task: 1
  figures:
    runtime: 15
    mem_mb: 4000
    cpus_per_task: 1
