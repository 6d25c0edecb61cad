#!/usr/bin/env bash
# workflow/slurm/smoke-test.sh -- end-to-end check of the SLURM machinery with a
# tiny throwaway Snakefile (written to a fresh directory under /tmp), through
# the project profile plus the local overlay:
#   1. local run (snakemake -c2) and SLURM run of the same workflow: same files
#      (byte for byte), resources reached sbatch (CPUs, memory, time limit),
#      the "experiments" group went out as SLURM job(s) holding several rules.
#   2. time limit: a rule that outlives its runtime is killed by SLURM
#      (state TIMEOUT), Snakemake fails and names the job, its output is gone;
#      a rerun finishes.
# Needs a running cluster (workflow/slurm/cluster.sh start) unless
# SMOKE_START_CLUSTER=1, in which case it starts one and stops it at the end.
# Prints timings; exits non-zero on the first failed check. Run from the
# repository root, with the project's venv active (snakemake + the plugin).
set -euo pipefail

REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
CLUSTER="$REPO/workflow/slurm/cluster.sh"
PROFILES=(--profile "$REPO/profiles/slurm" --profile "$REPO/workflow/slurm/local-profile")
WORK="$(mktemp -d /tmp/floedem-slurm-smoke.XXXXXX)"
pass=0
fail() { echo "FAIL: $*" >&2; echo "$pass passed, 1 failed"; exit 1; }
ok() { echo "ok: $*"; pass=$((pass + 1)); }

if [[ ${SMOKE_START_CLUSTER:-0} == 1 ]]; then
    t=$SECONDS
    "$CLUSTER" start
    echo "timing: cluster start $((SECONDS - t)) s"
    trap 't=$SECONDS; "$CLUSTER" stop; echo "timing: cluster stop $((SECONDS - t)) s"' EXIT
fi
"$CLUSTER" status >/dev/null || fail "cluster is not running (workflow/slurm/cluster.sh start)"

cat >"$WORK/Snakefile" <<'EOF'
SAMPLES = ["a", "b", "c", "d"]
SLEEP = config.get("slow_sleep", 0)


rule all:
    input:
        "results/summary.txt",


# short jobs, grouped (the profile sets group-components experiments=8)
rule short:
    output:
        "results/{s}.dat",
    log:
        "logs/short/{s}.log",
    resources:
        runtime=3,
        mem_mb=200,
        cpus_per_task=1,
    group:
        "experiments"
    shell:
        "seq 1 1000 | sed 's/^/{wildcards.s} /' > {output}; "
        "echo job=${{SLURM_JOB_ID:-none}} > {log}"


rule heavy:
    input:
        "results/{s}.dat",
    output:
        "results/{s}.sum",
    log:
        "logs/heavy/{s}.log",
    threads: 2
    resources:
        runtime=5,
        mem_mb=500,
        cpus_per_task=2,
    shell:
        "sha256sum {input} | cut -c1-64 > {output}; "
        "echo job=${{SLURM_JOB_ID:-none}} threads={threads} cpus=${{SLURM_CPUS_PER_TASK:-none}} > {log}"


# no cpus_per_task: the profile's default (cpus_per_task = threads) applies
rule summary:
    input:
        expand("results/{s}.sum", s=SAMPLES),
    output:
        "results/summary.txt",
    resources:
        runtime=2,
        mem_mb=100,
    shell:
        "cat {input} > {output}"


# for the time-limit check: killed by SLURM after 1 minute when slow_sleep > 60
rule slow:
    output:
        "results/slow.txt",
    resources:
        runtime=1,
        mem_mb=100,
        cpus_per_task=1,
    shell:
        "echo partial > {output}; sleep %d; echo done >> {output}" % SLEEP
EOF

cd "$WORK"
mkdir local slurm
cp Snakefile local/
cp Snakefile slurm/

# 1a. local reference run
t=$SECONDS
(cd local && snakemake -c2 -q all >../local.log 2>&1) || { tail -30 local.log; fail "local run"; }
echo "timing: local run $((SECONDS - t)) s"

# 1b. the same through SLURM
t=$SECONDS
(cd slurm && snakemake "${PROFILES[@]}" all >../slurm.log 2>&1) || { tail -40 slurm.log; fail "SLURM run"; }
echo "timing: SLURM run $((SECONDS - t)) s (tiny workflow, 10 jobs -> $(grep -c 'has been submitted with SLURM jobid' slurm.log) SLURM jobs)"

diff -r local/results slurm/results >/dev/null || fail "results differ between local and SLURM runs"
ok "results identical to the local run ($(find slurm/results -type f | wc -l) files)"

grep -q "Using profiles .*profiles/slurm and .*local-profile" slurm.log || fail "profiles not used"
ok "project profile + local overlay used"

# every job ran inside SLURM
for f in slurm/logs/short/*.log slurm/logs/heavy/*.log; do
    grep -q '^job=[0-9]' "$f" || fail "$f: not run inside a SLURM job"
done
ok "all jobs ran as SLURM jobs"

# the group: 4 'short' jobs in fewer SLURM jobs, each holding several rules
ngroup=$(cat slurm/logs/short/*.log | sort -u | wc -l)
((ngroup < 4)) || fail "group 'experiments' not grouped ($ngroup SLURM jobs for 4 rules)"
ok "group 'experiments': 4 short jobs in $ngroup SLURM job(s)"

# resources reached sbatch: heavy -> 2 CPUs, 500 MB, 5 min
hid=$(sed -n 's/^job=\([0-9]*\).*/\1/p' slurm/logs/heavy/a.log)
info=$(scontrol show job "$hid")
grep -q 'NumCPUs=2 ' <<<"$info" || fail "heavy: not 2 CPUs: $(grep NumCPUs <<<"$info")"
grep -q 'TimeLimit=00:05:00' <<<"$info" || fail "heavy: time limit not 5 min"
grep -q 'mem=500M' <<<"$info" || fail "heavy: memory not 500M: $(grep TRES <<<"$info")"
grep -q 'cpus=2' slurm/logs/heavy/a.log || fail "heavy: SLURM_CPUS_PER_TASK != 2 in the job step"
ok "heavy: sbatch got 2 CPUs, 500 MB, 5 min (SLURM job $hid)"

# 2. time limit
t=$SECONDS
if (cd slurm && snakemake "${PROFILES[@]}" results/slow.txt --config slow_sleep=300 >../timeout.log 2>&1); then
    fail "the over-time job did not fail"
fi
echo "timing: time-limit run $((SECONDS - t)) s (runtime=1 min)"
grep -q "SLURM status is: 'TIMEOUT'" timeout.log || { tail -30 timeout.log; fail "no TIMEOUT reported"; }
sid=$(sed -n "s/.*SLURM-job '\([0-9]*\)' failed.*/\1/p" timeout.log | head -1)
[[ $(squeue --noheader --states=all --jobs="$sid" --format=%T) == TIMEOUT ]] || fail "SLURM job $sid not in state TIMEOUT"
ok "over-time job killed by SLURM (job $sid, TIMEOUT) and reported by Snakemake"
[[ ! -e slurm/results/slow.txt ]] || fail "partial output slurm/results/slow.txt left behind: $(cat slurm/results/slow.txt)"
ok "no partial output left"
(cd slurm && snakemake "${PROFILES[@]}" results/slow.txt --config slow_sleep=0 >../rerun.log 2>&1) || { tail -30 rerun.log; fail "rerun failed"; }
[[ $(cat slurm/results/slow.txt) == $'partial\ndone' ]] || fail "rerun output wrong"
(cd slurm && snakemake "${PROFILES[@]}" -n all results/slow.txt 2>&1 | grep -q 'Nothing to be done') || fail "workflow not complete after rerun"
ok "rerun finished the workflow"

echo "logs in $WORK"
echo "$pass passed, 0 failed"
