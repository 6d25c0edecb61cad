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

# Per-rule resources, from the measured benchmark files of the full programme on one core of
# a 2-core development machine (benchmarks/**.tsv: s = wall seconds, max_rss = MB; largest
# job of each rule): runtime is at least 3x the largest s, rounded up to 5 min; mem_mb is at
# least 4x the largest max_rss (all near 107 MB). Scale runtime with N and the durations if
# you change them (the kernel's cost is linear in N x steps).
#   prepare_fill 0.7 s, prepare_compact 4.7 s, prepare_relax 3.5 s, run_sweep 67 s (12
#   experiments), run_divergence 53 s (10), run_snapshot 2.4 s, calibration_variant 63 s,
#   convergence_case 139 s, aggregate / figures / tables a few s.
set-resources:
  prepare_fill: {runtime: 5, mem_mb: 500, cpus_per_task: 1}
  prepare_compact: {runtime: 5, mem_mb: 500, cpus_per_task: 1}
  prepare_relax: {runtime: 5, mem_mb: 500, cpus_per_task: 1}
  run_sweep: {runtime: 5, mem_mb: 500, cpus_per_task: 1}
  run_divergence: {runtime: 5, mem_mb: 500, cpus_per_task: 1}
  run_snapshot: {runtime: 5, mem_mb: 500, cpus_per_task: 1}
  aggregate: {runtime: 5, mem_mb: 1000, cpus_per_task: 1}
  fig1: {runtime: 5, mem_mb: 1000, cpus_per_task: 1}
  yield_curve_figure: {runtime: 5, mem_mb: 1000, cpus_per_task: 1}
  tables: {runtime: 5, mem_mb: 1000, cpus_per_task: 1}
  calibration_variant: {runtime: 10, mem_mb: 500, cpus_per_task: 1}
  calibration_fit: {runtime: 5, mem_mb: 1000, cpus_per_task: 1}
  calibration_table: {runtime: 5, mem_mb: 1000, cpus_per_task: 1}
  calibrate: {runtime: 5, mem_mb: 1000, cpus_per_task: 1}
  convergence_case: {runtime: 10, mem_mb: 1000, cpus_per_task: 1}
  # a campaign (workflow/rules/campaigns.smk): its samples as the programme's, one experiment
  # a job (grouped as the programme's, `group: experiments`); scale with N as above
  campaign_fill: {runtime: 5, mem_mb: 500, cpus_per_task: 1}
  campaign_compact: {runtime: 5, mem_mb: 500, cpus_per_task: 1}
  campaign_relax: {runtime: 5, mem_mb: 500, cpus_per_task: 1}
  campaign_experiment: {runtime: 5, mem_mb: 500, cpus_per_task: 1}
  campaign_curves: {runtime: 5, mem_mb: 1000, cpus_per_task: 1}
  campaign_fits: {runtime: 5, mem_mb: 1000, cpus_per_task: 1}
  campaign_figure: {runtime: 5, mem_mb: 1000, cpus_per_task: 1}
