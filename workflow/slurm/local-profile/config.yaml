# Overlay for the single-node test cluster of workflow/slurm/cluster.sh.
# Use it AFTER the project profile; a later --profile overrides an earlier one
# key by key, so keep keys here that profiles/slurm does not set, or that must
# differ on the test cluster:
#   snakemake --profile profiles/slurm --profile workflow/slurm/local-profile ...
#
# (Do not pass --default-resources / --set-resources on the command line to
# adjust the project profile: a command-line value replaces the profile's whole
# mapping, so e.g. `--default-resources slurm_partition=x` drops runtime and
# mem_mb. The test cluster needs no partition anyway: its only partition is the
# default one.)

# The test cluster has no slurmdbd, so sacct cannot follow jobs (the plugin's
# default whenever sacct is installed); squeue asks slurmctld, which keeps
# finished jobs for MinJobAge=600 s.
slurm-status-command: squeue
# First status poll after 2 s instead of 40 s (needs MinJobAge >= 3 * this).
slurm-init-seconds-before-status-checks: 2
# Width of a group job (and cap on threads) = the cores of this one node;
# without it a group of 8 one-CPU jobs asks for 8 CPUs and stays PENDING
# for ever (reason PartitionConfig) on a 2-CPU node.
cores: all
# Keep the SLURM logs of successful jobs too (tests inspect them).
slurm-keep-successful-logs: true
latency-wait: 5
