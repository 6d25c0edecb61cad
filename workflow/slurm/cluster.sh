#!/usr/bin/env bash
# workflow/slurm/cluster.sh -- a throwaway single-node SLURM cluster on this
# machine, to test the workflow through Snakemake's SLURM executor against a
# real SLURM (Debian 12 packages, SLURM 22.05). Must run as root.
#
#   workflow/slurm/cluster.sh start    install if needed, configure, start munged,
#                                      slurmctld, slurmd; wait until the node is idle
#   workflow/slurm/cluster.sh status   daemons, sinfo, squeue (exit 1 if a daemon is down)
#   workflow/slurm/cluster.sh stop     cancel jobs, stop the daemons, remove the
#                                      /etc/slurm/slurm.conf link
#   workflow/slurm/cluster.sh purge    stop, then delete the state directory
#   workflow/slurm/cluster.sh install  only the idempotent apt-get step
#
# Environment
#   FLOEDEM_SLURM_DIR            state directory: slurm.conf, munge key/socket/log,
#                                spool, controller state, logs, pid files
#                                (default /tmp/floedem-slurm)
#   FLOEDEM_SLURM_PARTITION      name of the one (default) partition (default "local")
#   FLOEDEM_SLURM_START_TIMEOUT  seconds to wait for the node to become idle (default 60)
#
# Running a workflow through it (from the repository root):
#   workflow/slurm/cluster.sh start
#   snakemake --profile profiles/slurm --profile workflow/slurm/local-profile <targets>
#   workflow/slurm/cluster.sh stop
# The second profile is an overlay for this test cluster only (status via
# squeue, short polling, group width = this machine's cores); see below.
#
# ---------------------------------------------------------------------------
# What it sets up
#   * munged with its own key, socket, pid file and log under $FLOEDEM_SLURM_DIR/munge;
#     slurm.conf points SLURM at that socket (AuthInfo=socket=...).
#   * slurmctld and slurmd as root, this host both controller and the only
#     compute node, addressed as 127.0.0.1 (nothing leaves the machine). The
#     NodeName line is `slurmd -C`: the real CPU layout and RealMemory.
#   * no cgroups: ProctrackType=proctrack/linuxproc, TaskPlugin=task/none,
#     JobAcctGatherType=jobacct_gather/none. Consequence: mem_mb and
#     cpus_per_task are reserved by the scheduler (select/cons_tres,
#     CR_Core_Memory: two 1-CPU jobs share the node, a 2-CPU job runs alone)
#     but not enforced on the processes; a time limit IS enforced (TIMEOUT).
#   * no accounting database: AccountingStorageType=accounting_storage/none,
#     no slurmdbd, no MariaDB (see "Job states").
#   * daemons started directly, not through systemd (which need not run, e.g.
#     in containers and CI). `start` clears old controller state (slurmctld -c).
#   * every SLURM client (sbatch, squeue, scontrol, and `srun` inside the jobs)
#     must read this slurm.conf. SLURM_CONF is not enough: the job-step side of
#     the plugin (snakemake-executor-plugin-slurm-jobstep) removes all SLURM_*
#     variables, SLURM_CONF included, before it runs `srun` inside a job. So
#     `start` links /etc/slurm/slurm.conf -> $FLOEDEM_SLURM_DIR/slurm.conf, and
#     refuses if a real /etc/slurm/slurm.conf is present (it never overwrites a
#     real cluster's configuration); `stop` removes the link again.
#
# Job states: what snakemake-executor-plugin-slurm needs. Checked in the
# source of version 2.8.0 (with snakemake-executor-plugin-slurm-jobstep
# 0.6.1, both pinned in requirements.lock) and on this cluster.
#   * The plugin polls a "status command", executor setting
#     --slurm-status-command sacct|squeue (job_status_query.py):
#       sacct -X --parsable2 --clusters all --noheader --format=JobIdRaw,State \
#             --starttime <now-2 days> --endtime now --name <run uuid>
#       squeue --format=%i|%T --states=all --noheader --name <run uuid>
#   * Default: `sacct` whenever a sacct binary is on PATH, and Debian's
#     slurm-client always installs one. Without slurmdbd sacct exits 1 with
#       "Slurm accounting storage is disabled"
#     The plugin logs (--verbose) "SLURM query command failed: Slurm accounting
#     storage is disabled", drops the job from its active list after 5 failed
#     attempts and then waits for ever ("No active jobs; skipping status query."):
#     the job COMPLETED in SLURM, Snakemake never notices. Seen here: a
#     one-level run still waiting after 14 minutes (SIGTERM at 200 s only made
#     it "exit after finishing currently running jobs"); killed by hand.
#   * `squeue --states=all` asks slurmctld itself, and slurmctld keeps finished
#     jobs (COMPLETED, FAILED, TIMEOUT, CANCELLED, OUT_OF_MEMORY, ...) for
#     MinJobAge seconds. The plugin honours `squeue` only while
#     MinJobAge >= 3 * --slurm-init-seconds-before-status-checks (default 40 s,
#     i.e. 120 s); below that it switches back to sacct by itself. Here
#     MinJobAge=600.
#   => Accounting (slurmdbd + database) is NOT needed. The simplest thing that
#      works for real: no slurmdbd, and Snakemake with
#      --slurm-status-command squeue (set in workflow/slurm/local-profile).
#      Lost with squeue: for a failed job the plugin cannot ask sacct for the
#      per-step reason; it reports e.g. "SLURM-job '7' failed, SLURM status is:
#      'TIMEOUT'. Detailed failure reason unavailable (status command is not
#      'sacct')." -- the SLURM state itself (TIMEOUT, FAILED, ...) is reported.
#   * Other plugin calls that touch accounting, harmless here: without a
#     slurm_account resource it tries to guess one with sacct (fails, warns
#     "Unable to guess SLURM account. Trying to proceed without.") and submits
#     without -A. With a slurm_account it validates it: sacctmgr fails ("You
#     are not running a supported accounting_storage plugin"), sshare prints
#     nothing, the plugin warns "Both 'sacctmgr' and 'sshare' returned empty
#     results for account '...'. Proceeding without account validation." and
#     submits with -A <it>, which SLURM accepts (no accounting, no
#     enforcement). So the profile's slurm_account placeholder, filled in,
#     does not break this cluster. (--slurm-no-account exists in 2.8.0 but
#     the code never reads it.)
#   * Partition: the only partition is Default=YES; the plugin finds it with
#     `sinfo -o %P` and submits with -p <it>. No slurm_partition needed (one
#     naming another partition makes sbatch fail).
#   * On real clusters (they run slurmdbd) keep the plugin's default, sacct.
# ---------------------------------------------------------------------------
set -euo pipefail

STATE="${FLOEDEM_SLURM_DIR:-/tmp/floedem-slurm}"
PARTITION="${FLOEDEM_SLURM_PARTITION:-local}"
START_TIMEOUT="${FLOEDEM_SLURM_START_TIMEOUT:-60}"
CONF="$STATE/slurm.conf"
ETC_CONF=/etc/slurm/slurm.conf
MUNGE_DIR="$STATE/munge"
MUNGE_SOCKET="$MUNGE_DIR/munge.socket"
HOST="$(hostname -s)"
PACKAGES=(slurm-wlm slurmctld slurmd munge slurm-client)
APT_LOG=/tmp/floedem-slurm-apt.log

log() { printf '[cluster.sh] %s\n' "$*" >&2; }
die() { printf '[cluster.sh] ERROR: %s\n' "$*" >&2; exit 1; }
need_root() { [[ $(id -u) -eq 0 ]] || die "must run as root (apt-get, daemons, /etc/slurm link)"; }

# All SLURM client calls of this script go through this, with our config.
# (Never run one before slurm.conf exists: without a config a client falls
# back to a DNS SRV lookup for the controller, i.e. network traffic.)
sl() { SLURM_CONF="$CONF" "$@"; }

pkg_version() { dpkg-query -W -f='${Version}' slurm-client 2>/dev/null || echo unknown; }

have_all() {
    local b
    for b in slurmctld slurmd munged munge unmunge sbatch squeue sinfo srun scontrol scancel; do
        command -v "$b" >/dev/null 2>&1 || return 1
    done
}

cmd_install() {
    need_root
    if have_all; then
        log "SLURM $(pkg_version) and munge already installed"
        return 0
    fi
    log "installing ${PACKAGES[*]} with apt-get (log: $APT_LOG)"
    export DEBIAN_FRONTEND=noninteractive
    # postinst tries to start the services; in containers policy-rc.d denies
    # that ("invoke-rc.d: policy-rc.d denied execution of start."), which is
    # fine: we start our own daemons.
    if ! apt-get install -y --no-install-recommends "${PACKAGES[@]}" >"$APT_LOG" 2>&1; then
        log "install failed without a fresh package list; running apt-get update"
        apt-get update >>"$APT_LOG" 2>&1 || true
        apt-get install -y --no-install-recommends "${PACKAGES[@]}" >>"$APT_LOG" 2>&1 ||
            { tail -20 "$APT_LOG" >&2; die "apt-get install failed (log: $APT_LOG)"; }
    fi
    # Where systemd does run, the packages may have started the distribution's
    # daemons; stop them so that they do not hold our ports.
    if command -v systemctl >/dev/null 2>&1 && [[ -d /run/systemd/system ]]; then
        systemctl stop slurmctld slurmd >/dev/null 2>&1 || true
    fi
    have_all || die "packages installed but SLURM/munge binaries are missing"
    log "installed SLURM $(pkg_version)"
}

pid_alive() { [[ -s "$1" ]] && kill -0 "$(cat "$1")" 2>/dev/null; }

write_conf() {
    local node_line
    # e.g. NodeName=vm CPUs=2 Boards=1 SocketsPerBoard=1 CoresPerSocket=2 ThreadsPerCore=1 RealMemory=24105
    node_line=$(slurmd -C | head -1)
    [[ $node_line == "NodeName=$HOST "* ]] || die "unexpected 'slurmd -C' output: $node_line"
    cat >"$CONF" <<EOF
# Generated by workflow/slurm/cluster.sh: single-node throwaway test cluster.
ClusterName=floedem
SlurmctldHost=${HOST}(127.0.0.1)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=${MUNGE_SOCKET}
SlurmctldPort=6817
SlurmdPort=6818
StateSaveLocation=${STATE}/ctld
SlurmdSpoolDir=${STATE}/spool
SlurmctldPidFile=${STATE}/run/slurmctld.pid
SlurmdPidFile=${STATE}/run/slurmd.pid
SlurmctldLogFile=${STATE}/log/slurmctld.log
SlurmdLogFile=${STATE}/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
# no cgroups
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
# no accounting database (see the header of workflow/slurm/cluster.sh)
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
# cores and memory are allocated resources
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
# a job without --mem must not reserve the whole node
DefMemPerCPU=1000
MpiDefault=none
ReturnToService=2
# finished jobs stay visible to 'squeue --states=all' for 10 minutes: the
# plugin's squeue status command needs MinJobAge >= 3 * its first poll delay
MinJobAge=600
# a job past its time limit is killed at the next check (no grace period)
OverTimeLimit=0
KillWait=5
InactiveLimit=0
SlurmctldTimeout=30
SlurmdTimeout=60
${node_line} NodeAddr=127.0.0.1 State=UNKNOWN
PartitionName=${PARTITION} Nodes=${HOST} Default=YES MaxTime=INFINITE State=UP
EOF
}

start_munge() {
    if pid_alive "$MUNGE_DIR/munged.pid"; then
        log "munged already running (pid $(cat "$MUNGE_DIR/munged.pid"))"
        return 0
    fi
    # munged insists that every user can reach its socket ("Socket is
    # inaccessible: execute permissions for all required on ..." for a 0700
    # directory), so the directory is 0755 and only the key itself is 0400.
    mkdir -p "$MUNGE_DIR"
    chmod 0755 "$MUNGE_DIR"
    if [[ ! -s "$MUNGE_DIR/munge.key" ]]; then
        log "creating munge key $MUNGE_DIR/munge.key"
        (umask 077 && dd if=/dev/urandom of="$MUNGE_DIR/munge.key" bs=1024 count=1 status=none)
    fi
    chmod 0400 "$MUNGE_DIR/munge.key"
    rm -f "$MUNGE_SOCKET" "$MUNGE_SOCKET.lock"
    munged \
        --key-file="$MUNGE_DIR/munge.key" \
        --socket="$MUNGE_SOCKET" \
        --pid-file="$MUNGE_DIR/munged.pid" \
        --log-file="$MUNGE_DIR/munged.log" \
        --seed-file="$MUNGE_DIR/munged.seed" ||
        die "munged failed to start (log: $MUNGE_DIR/munged.log)"
    for _ in $(seq 50); do
        [[ -S $MUNGE_SOCKET ]] && break
        sleep 0.1
    done
    munge --socket="$MUNGE_SOCKET" -n | unmunge --socket="$MUNGE_SOCKET" >/dev/null ||
        die "munge credential round trip failed (log: $MUNGE_DIR/munged.log)"
}

link_etc_conf() {
    mkdir -p /etc/slurm
    if [[ -L $ETC_CONF ]]; then
        local other
        other=$(dirname "$(readlink "$ETC_CONF")")
        if [[ $other != "$STATE" ]] && pid_alive "$other/run/slurmctld.pid"; then
            die "another cluster.sh cluster is running (state in $other): stop it first (FLOEDEM_SLURM_DIR=$other $0 stop)"
        fi
        ln -sfn "$CONF" "$ETC_CONF"
    elif [[ -e $ETC_CONF ]]; then
        die "$ETC_CONF exists and is not a link made by this script: refusing to replace a real SLURM configuration"
    else
        ln -s "$CONF" "$ETC_CONF"
    fi
}

node_state() { sl sinfo --noheader --nodes="$HOST" --format=%T 2>/dev/null | head -1; }

dump_logs() {
    sl sinfo -R >&2 || true
    tail -n 20 "$STATE/log/slurmctld.log" "$STATE/log/slurmd.log" "$MUNGE_DIR/munged.log" >&2 2>/dev/null || true
}

cmd_start() {
    need_root
    local t0=$SECONDS
    cmd_install
    mkdir -p "$STATE"/{ctld,spool,run,log}
    write_conf
    link_etc_conf
    start_munge
    if pid_alive "$STATE/run/slurmctld.pid"; then
        log "slurmctld already running (pid $(cat "$STATE/run/slurmctld.pid")); reconfiguring"
        sl scontrol reconfigure || die "scontrol reconfigure failed"
    else
        # -c: start clean (no jobs or node state from an earlier run)
        sl slurmctld -c -f "$CONF" || { dump_logs; die "slurmctld failed to start"; }
    fi
    if ! pid_alive "$STATE/run/slurmd.pid"; then
        sl slurmd -f "$CONF" || { dump_logs; die "slurmd failed to start"; }
    fi
    local t_daemons=$SECONDS deadline=$((SECONDS + START_TIMEOUT)) st=""
    while ((SECONDS < deadline)); do
        if ((SECONDS - t_daemons >= 2)); then
            pid_alive "$STATE/run/slurmctld.pid" || { dump_logs; die "slurmctld exited"; }
            pid_alive "$STATE/run/slurmd.pid" || { dump_logs; die "slurmd exited"; }
        fi
        st=$(node_state || true)
        case "$st" in
        idle | mixed | allocated) break ;;
        down* | drain* | fail*) sl scontrol update nodename="$HOST" state=resume >/dev/null 2>&1 || true ;;
        esac
        sleep 0.2
    done
    case "$st" in
    idle | mixed | allocated) ;;
    *)
        log "node state: '${st}'"
        dump_logs
        die "node $HOST did not become idle within ${START_TIMEOUT}s (state in $STATE)"
        ;;
    esac
    log "cluster up in $((SECONDS - t0))s: partition '$PARTITION' (default), node $HOST $st, state in $STATE"
    sl sinfo --Node --long >&2
}

stop_pidfile() { # name pidfile
    local name=$1 pidfile=$2 pid
    [[ -s $pidfile ]] || return 0
    pid=$(cat "$pidfile")
    if kill -0 "$pid" 2>/dev/null; then
        kill -TERM "$pid" 2>/dev/null || true
        for _ in $(seq 100); do
            kill -0 "$pid" 2>/dev/null || break
            sleep 0.1
        done
        if kill -0 "$pid" 2>/dev/null; then
            log "$name (pid $pid) still running after 10 s; sending KILL"
            kill -KILL "$pid" 2>/dev/null || true
        fi
        log "stopped $name (pid $pid)"
    fi
    rm -f "$pidfile"
}

cmd_stop() {
    need_root
    if [[ -e $CONF ]] && pid_alive "$STATE/run/slurmctld.pid" && pid_alive "$STATE/run/slurmd.pid"; then
        # Cancel what is left, and give the job steps a moment to end: slurmstepd
        # processes outlive slurmd, so stopping the daemons first would orphan them.
        local left
        sl scancel --quiet --partition="$PARTITION" 2>/dev/null || true
        for _ in $(seq 40); do
            left=$(sl squeue --noheader --states=RUNNING,COMPLETING,PENDING,CONFIGURING,SUSPENDED 2>/dev/null | wc -l) || left=0
            ((left == 0)) && break
            sleep 0.5
        done
        ((left == 0)) || log "warning: $left job(s) still not finished when stopping slurmd"
    fi
    stop_pidfile slurmd "$STATE/run/slurmd.pid"
    stop_pidfile slurmctld "$STATE/run/slurmctld.pid"
    stop_pidfile munged "$MUNGE_DIR/munged.pid"
    if [[ -L $ETC_CONF && $(readlink "$ETC_CONF") == "$CONF" ]]; then
        rm -f "$ETC_CONF"
    fi
}

cmd_status() {
    local rc=0 n f
    for n in munged:"$MUNGE_DIR/munged.pid" slurmctld:"$STATE/run/slurmctld.pid" slurmd:"$STATE/run/slurmd.pid"; do
        f=${n#*:}
        if pid_alive "$f"; then
            echo "${n%%:*}: running (pid $(cat "$f"))"
        else
            echo "${n%%:*}: not running"
            rc=1
        fi
    done
    if ((rc == 0)); then
        sl sinfo
        sl squeue --states=all
    fi
    return $rc
}

case "${1:-}" in
install) cmd_install ;;
start) cmd_start ;;
stop) cmd_stop ;;
purge) cmd_stop && rm -rf "$STATE" ;;
status) cmd_status ;;
*)
    sed -n '2,12p' "$0" >&2
    exit 2
    ;;
esac
