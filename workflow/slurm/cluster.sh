#!/usr/bin/env bash
# workflow/slurm/cluster.sh -- a throwaway single-node SLURM cluster on this
# machine, for testing the Snakemake SLURM executor against a real SLURM.
#
# Usage (as root):
#   workflow/slurm/cluster.sh start    # install if needed, configure, start, wait for idle node
#   workflow/slurm/cluster.sh status   # daemons, sinfo, squeue
#   workflow/slurm/cluster.sh stop     # cancel jobs, stop daemons, remove /etc/slurm/slurm.conf link
#   workflow/slurm/cluster.sh purge    # stop + delete the state directory
#   workflow/slurm/cluster.sh install  # only the (idempotent) apt-get step
#
# Environment:
#   FLOEDEM_SLURM_DIR   state directory (config, munge key + socket, spool,
#                       logs, pid files); default /tmp/floedem-slurm
#   FLOEDEM_SLURM_PARTITION  name of the single (default) partition; default "local"
#   FLOEDEM_SLURM_START_TIMEOUT  seconds to wait for the node to be idle; default 60
#
# What it sets up
#   * munged with its own key, socket, pid and log under $FLOEDEM_SLURM_DIR/munge
#     (slurm.conf points at that socket through AuthInfo=socket=...).
#   * slurmctld + slurmd, both as root, this host as controller and the only
#     compute node, addressed as 127.0.0.1 (no traffic leaves the machine).
#     NodeName line = `slurmd -C` (real CPU/socket/core layout and RealMemory).
#   * no cgroups (ProctrackType=proctrack/linuxproc, TaskPlugin=task/none,
#     JobAcctGatherType=jobacct_gather/none); SelectType=select/cons_tres with
#     CR_Core_Memory so cpus_per_task and mem_mb are real, enforced allocations
#     (two 1-CPU jobs run side by side on a 2-CPU machine, a 2-CPU job alone).
#   * NO accounting database: AccountingStorageType=accounting_storage/none,
#     no slurmdbd, no MariaDB. See "Job states" below for why that is enough.
#   * The daemons are started directly (not through systemd, which need not be
#     running, e.g. in containers and CI).
#   * Client commands (sbatch, squeue, srun, ...) must find the same slurm.conf.
#     Snakemake's job-step plugin strips every SLURM_* variable (SLURM_CONF
#     included) before it calls `srun` inside a job, so SLURM_CONF alone is not
#     enough: the script links /etc/slurm/slurm.conf -> $FLOEDEM_SLURM_DIR/slurm.conf
#     (and refuses to start if a real /etc/slurm/slurm.conf is there, so it never
#     clobbers a real cluster's configuration). `stop` removes the link.
#
# Job states: what snakemake-executor-plugin-slurm needs (checked for 2.8.0,
# the version pinned in workflow/slurm/requirements.txt)
#   * The plugin follows jobs with a "status command", executor setting
#     `slurm-status-command` = `sacct` or `squeue`
#     (snakemake_executor_plugin_slurm/job_status_query.py):
#       sacct -X --parsable2 --clusters all --noheader --format=JobIdRaw,State
#             --starttime <now-2d> --endtime now --name <run uuid>
#       squeue --format='%i|%T' --states=all --noheader --name <run uuid>
#   * Its default is `sacct` whenever a `sacct` binary is on PATH -- and Debian's
#     slurm-client always installs one. Without slurmdbd, sacct here answers
#       "sacct: error: Problem talking to the database: Connection refused"
#     and exits 1 (with AccountingStorageType=accounting_storage/none it
#     prints "Slurm accounting storage is disabled"), so the status query
#     fails every time and the run never sees a job finish.
#   * `squeue --states=all` asks slurmctld directly and lists finished jobs
#     (COMPLETED, FAILED, TIMEOUT, CANCELLED, OUT_OF_MEMORY, ...) for MinJobAge
#     seconds after they end. The plugin only honours `squeue` when
#     MinJobAge >= 3 * slurm-init-seconds-before-status-checks (default 40 s,
#     so 120 s); below that it silently switches back to sacct. We set
#     MinJobAge=600.
#   => Accounting (slurmdbd + a database) is NOT required. The simplest thing
#      that works: this cluster without slurmdbd, and snakemake run with
#        --slurm-status-command squeue
#      (optionally --slurm-init-seconds-before-status-checks 5 for short tests).
#      What is lost with squeue: on a failed job the plugin cannot ask sacct for
#      the per-step reason; it reports "SLURM status is: 'TIMEOUT'. Detailed
#      failure reason unavailable (status command is not 'sacct')."
#   * Other plugin calls that touch accounting, all harmless here: with no
#     slurm_account resource it tries to guess one with `sacct` (fails, logs a
#     warning, submits without -A); with a slurm_account it validates it with
#     sacctmgr, then sshare -- do NOT set slurm_account on this cluster, that
#     validation fails without slurmdbd. The plugin setting
#     `slurm-no-account` exists in 2.8.0 but is not used by the code.
#   * Partition: the single partition is Default=YES, so the plugin finds it via
#     `sinfo -o %P`; passing slurm_partition=$FLOEDEM_SLURM_PARTITION also works.
#   * Real clusters almost always run slurmdbd: keep the default (sacct) there.
set -euo pipefail

STATE="${FLOEDEM_SLURM_DIR:-/tmp/floedem-slurm}"
PARTITION="${FLOEDEM_SLURM_PARTITION:-local}"
START_TIMEOUT="${FLOEDEM_SLURM_START_TIMEOUT:-60}"
CONF="$STATE/slurm.conf"
ETC_CONF=/etc/slurm/slurm.conf
MUNGE_DIR="$STATE/munge"
MUNGE_SOCKET="$MUNGE_DIR/munge.socket"
PACKAGES=(slurm-wlm slurmctld slurmd munge slurm-client)

log() { printf '[cluster.sh] %s\n' "$*" >&2; }
die() { printf '[cluster.sh] ERROR: %s\n' "$*" >&2; exit 1; }

need_root() { [[ $(id -u) -eq 0 ]] || die "must run as root (daemons, apt-get, /etc/slurm link)"; }

have_all() {
    local b
    for b in slurmctld slurmd munged munge sbatch squeue sinfo srun scontrol; do
        command -v "$b" >/dev/null 2>&1 || return 1
    done
}

cmd_install() {
    need_root
    if have_all; then
        log "SLURM and munge already installed ($(sinfo --version))"
        return 0
    fi
    log "installing ${PACKAGES[*]} with apt-get"
    export DEBIAN_FRONTEND=noninteractive
    # The packages' postinst scripts try to start services; in a container
    # policy-rc.d usually denies that, which is fine: we start them ourselves.
    if ! apt-get install -y --no-install-recommends "${PACKAGES[@]}" >"/tmp/floedem-slurm-apt.log" 2>&1; then
        apt-get update >>"/tmp/floedem-slurm-apt.log" 2>&1 || true
        apt-get install -y --no-install-recommends "${PACKAGES[@]}" >>"/tmp/floedem-slurm-apt.log" 2>&1 ||
            { tail -20 /tmp/floedem-slurm-apt.log >&2; die "apt-get install failed (log: /tmp/floedem-slurm-apt.log)"; }
    fi
    # The Debian packages' postinst may have started daemons with the
    # distribution's defaults (on machines where systemd runs); stop those so
    # they do not fight over ports with ours.
    if command -v systemctl >/dev/null 2>&1 && [[ -d /run/systemd/system ]]; then
        systemctl stop slurmctld slurmd >/dev/null 2>&1 || true
    fi
    have_all || die "packages installed but some binaries are missing"
    log "installed $(sinfo --version)"
}

pid_alive() { [[ -s "$1" ]] && kill -0 "$(cat "$1")" 2>/dev/null; }

write_conf() {
    local host node_line
    host=$(hostname -s)
    # `slurmd -C` prints this host's real layout, e.g.
    # NodeName=vm CPUs=2 Boards=1 SocketsPerBoard=1 CoresPerSocket=2 ThreadsPerCore=1 RealMemory=24105
    node_line=$(slurmd -C | head -1)
    [[ $node_line == NodeName=* ]] || die "unexpected 'slurmd -C' output: $node_line"
    cat >"$CONF" <<EOF
# Generated by workflow/slurm/cluster.sh -- single-node throwaway cluster.
ClusterName=floedem
SlurmctldHost=${host}(127.0.0.1)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=${MUNGE_SOCKET}
SlurmctldPort=6817
SlurmdPort=6818
StateSaveLocation=${STATE}/ctld
SlurmdSpoolDir=${STATE}/spool/%n
SlurmctldPidFile=${STATE}/run/slurmctld.pid
SlurmdPidFile=${STATE}/run/slurmd-%n.pid
SlurmctldLogFile=${STATE}/log/slurmctld.log
SlurmdLogFile=${STATE}/log/slurmd-%n.log
SlurmctldDebug=info
SlurmdDebug=info
# no cgroups
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
# no accounting database (see the header of cluster.sh)
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
# scheduling: allocate cores and memory, so resources are really reserved
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
MpiDefault=none
ReturnToService=2
# keep finished jobs visible to 'squeue --states=all' for 10 minutes: the
# executor plugin's squeue status command relies on it
MinJobAge=600
# a job over its time limit is killed at once (no grace period)
OverTimeLimit=0
KillWait=5
InactiveLimit=0
SlurmctldTimeout=30
SlurmdTimeout=60
${node_line} NodeAddr=127.0.0.1 State=UNKNOWN
PartitionName=${PARTITION} Nodes=${host} Default=YES MaxTime=INFINITE State=UP
EOF
}

start_munge() {
    if pid_alive "$MUNGE_DIR/munged.pid"; then
        log "munged already running (pid $(cat "$MUNGE_DIR/munged.pid"))"
        return 0
    fi
    mkdir -p "$MUNGE_DIR"
    chmod 0700 "$MUNGE_DIR"
    if [[ ! -s "$MUNGE_DIR/munge.key" ]]; then
        log "creating munge key"
        dd if=/dev/urandom of="$MUNGE_DIR/munge.key" bs=1024 count=1 status=none
    fi
    chmod 0400 "$MUNGE_DIR/munge.key"
    # munged runs as root here; --force accepts the key/socket living below
    # /tmp (a world-writable, sticky parent directory).
    munged --force \
        --key-file="$MUNGE_DIR/munge.key" \
        --socket="$MUNGE_SOCKET" \
        --pid-file="$MUNGE_DIR/munged.pid" \
        --log-file="$MUNGE_DIR/munged.log" \
        --seed-file="$MUNGE_DIR/munged.seed"
    local i
    for i in $(seq 50); do
        [[ -S $MUNGE_SOCKET ]] && break
        sleep 0.1
    done
    munge --socket="$MUNGE_SOCKET" -n | unmunge --socket="$MUNGE_SOCKET" >/dev/null ||
        die "munge credential round trip failed (log: $MUNGE_DIR/munged.log)"
}

link_etc_conf() {
    mkdir -p /etc/slurm
    if [[ -L $ETC_CONF ]]; then
        ln -sfn "$CONF" "$ETC_CONF"
    elif [[ -e $ETC_CONF ]]; then
        die "$ETC_CONF exists and is not our link: refusing to overwrite a real SLURM configuration"
    else
        ln -s "$CONF" "$ETC_CONF"
    fi
}

node_state() { sinfo --noheader --node="$(hostname -s)" --format=%T 2>/dev/null | head -1; }

cmd_start() {
    need_root
    local t0=$SECONDS
    cmd_install
    mkdir -p "$STATE"/{ctld,spool,run,log}
    write_conf
    link_etc_conf
    start_munge
    export SLURM_CONF="$CONF"
    if pid_alive "$STATE/run/slurmctld.pid"; then
        log "slurmctld already running; reconfiguring"
        scontrol reconfigure || true
    else
        # -i: ignore (possibly stale) saved state from an earlier run
        slurmctld -f "$CONF" -i || die "slurmctld failed to start; see $STATE/log/slurmctld.log"
    fi
    local host
    host=$(hostname -s)
    if ! pid_alive "$STATE/run/slurmd-$host.pid"; then
        slurmd -f "$CONF" || die "slurmd failed to start; see $STATE/log/slurmd-$host.log"
    fi
    local deadline=$((SECONDS + START_TIMEOUT)) st=""
    while ((SECONDS < deadline)); do
        st=$(node_state || true)
        case "$st" in
        idle | mixed | allocated) break ;;
        down* | drain* | fail*)
            # e.g. left over from an earlier run: put it back in service
            scontrol update nodename="$host" state=resume >/dev/null 2>&1 || true ;;
        esac
        sleep 0.5
    done
    case "$st" in
    idle | mixed | allocated) ;;
    *)
        log "node state: '${st}'"
        sinfo -R >&2 || true
        tail -20 "$STATE/log/slurmctld.log" "$STATE/log/slurmd-$host.log" >&2 || true
        die "node did not become idle within ${START_TIMEOUT}s"
        ;;
    esac
    log "cluster up in $((SECONDS - t0))s: partition '$PARTITION', node $host ($st), state in $STATE"
    sinfo
}

stop_pidfile() {  # name pidfile
    local name=$1 pidfile=$2 pid i
    [[ -s $pidfile ]] || return 0
    pid=$(cat "$pidfile")
    if kill -0 "$pid" 2>/dev/null; then
        kill -TERM "$pid" 2>/dev/null || true
        for i in $(seq 100); do
            kill -0 "$pid" 2>/dev/null || break
            sleep 0.1
        done
        if kill -0 "$pid" 2>/dev/null; then
            log "$name (pid $pid) did not stop; sending KILL"
            kill -KILL "$pid" 2>/dev/null || true
        fi
        log "stopped $name (pid $pid)"
    fi
    rm -f "$pidfile"
}

cmd_stop() {
    need_root
    local host
    host=$(hostname -s)
    if [[ -e $CONF ]] && pid_alive "$STATE/run/slurmctld.pid"; then
        SLURM_CONF="$CONF" scancel --full --quiet --partition="$PARTITION" 2>/dev/null || true
    fi
    stop_pidfile slurmd "$STATE/run/slurmd-$host.pid"
    stop_pidfile slurmctld "$STATE/run/slurmctld.pid"
    stop_pidfile munged "$MUNGE_DIR/munged.pid"
    if [[ -L $ETC_CONF && $(readlink "$ETC_CONF") == "$CONF" ]]; then
        rm -f "$ETC_CONF"
    fi
}

cmd_status() {
    local host rc=0
    host=$(hostname -s)
    local n f
    for n in munged:"$MUNGE_DIR/munged.pid" slurmctld:"$STATE/run/slurmctld.pid" slurmd:"$STATE/run/slurmd-$host.pid"; do
        f=${n#*:}
        if pid_alive "$f"; then echo "${n%%:*}: running (pid $(cat "$f"))"; else echo "${n%%:*}: not running"; rc=1; fi
    done
    if ((rc == 0)); then
        SLURM_CONF="$CONF" sinfo
        SLURM_CONF="$CONF" squeue --states=all
    fi
    return $rc
}

case "${1:-}" in
install) cmd_install ;;
start) cmd_start ;;
stop) cmd_stop ;;
purge) cmd_stop; rm -rf "$STATE" ;;
status) cmd_status ;;
env) echo "export SLURM_CONF=$CONF" ;;
*)
    sed -n '2,11p' "$0" >&2
    exit 2
    ;;
esac
