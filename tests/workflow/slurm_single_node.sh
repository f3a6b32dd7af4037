#!/usr/bin/env bash
# A real single-node Slurm cluster on the local host, for the workflow's cluster test.
#
#   slurm_single_node.sh start STATE_DIR   install (if missing), configure and start munged,
#                                          slurmctld and slurmd; wait until the node is idle
#   slurm_single_node.sh stop  STATE_DIR   cancel the cluster's jobs and stop the three daemons
#
# Everything the cluster writes lives in STATE_DIR (keep its path short: it holds the munge
# socket, and Unix socket paths are limited to 108 bytes): the munge key and socket, slurm.conf,
# the controller's state, the node's spool, pid files and logs. No service manager is needed (the
# daemons are started directly, as root). The one file outside STATE_DIR is a symlink
# /etc/slurm/slurm.conf -> STATE_DIR/slurm.conf, made at start and removed at stop, so every
# Slurm client finds this cluster as on a real one: snakemake-executor-plugin-slurm-jobstep
# drops SLURM_* variables (SLURM_CONF too) before the `srun` it runs inside each job, so that
# srun finds the configuration only at the default path. The script refuses to start when
# that path holds another configuration.
#
# The packages are Debian's (slurm-wlm, munge); they are installed with apt-get only when a
# command is missing. Without slurmdbd there is no job accounting (`sacct` has nothing to ask),
# so MinJobAge keeps finished jobs visible to `squeue --states=all` for five minutes: the
# executor plugin's status command must be `squeue`.
#
# Ports: SLURM_TEST_CTLD_PORT (default 6817) and SLURM_TEST_SLURMD_PORT (default 6818).
set -euo pipefail

die() { echo "slurm_single_node.sh: $*" >&2; exit 1; }

[ $# -eq 2 ] || die "usage: $0 start|stop STATE_DIR"
action=$1
state=$(realpath -m "$2")
conf=$state/slurm.conf
socket=$state/munge/munge.socket.2
ctld_port=${SLURM_TEST_CTLD_PORT:-6817}
slurmd_port=${SLURM_TEST_SLURMD_PORT:-6818}

install_if_missing() {
    local missing=0 cmd
    for cmd in munged mungekey munge slurmctld slurmd sbatch squeue scontrol sinfo; do
        command -v "$cmd" >/dev/null || missing=1
    done
    [ "$missing" -eq 0 ] && return 0
    [ "$(id -u)" -eq 0 ] || die "slurm-wlm/munge are not installed and installing them needs root"
    echo "installing Debian packages slurm-wlm and munge" >&2
    # Keep the packages' init scripts from starting system-wide daemons during the install
    # (the standard policy-rc.d switch); this script starts its own daemons below.
    local policy=/usr/sbin/policy-rc.d own_policy=0
    if [ ! -e "$policy" ]; then
        printf '#!/bin/sh\nexit 101\n' >"$policy" && chmod 0755 "$policy" && own_policy=1
    fi
    local rc=0
    {
        DEBIAN_FRONTEND=noninteractive apt-get update -qq &&
            DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
                slurm-wlm munge >/dev/null
    } || rc=$?
    [ "$own_policy" -eq 1 ] && rm -f "$policy"
    [ "$rc" -eq 0 ] || die "apt-get install slurm-wlm munge failed (exit $rc)"
}

# Print the log's last lines and fail.
fail_with_log() {
    local message=$1 log=$2
    echo "slurm_single_node.sh: $message; last lines of $log:" >&2
    tail -n 30 "$log" >&2 2>/dev/null || true
    exit 1
}

start_munge() {
    # munged insists: the socket's folder (and its parents) searchable by all, writable only by
    # its owner; the key readable only by its owner.
    mkdir -p "$state/munge"
    chmod 0755 "$state" "$state/munge"
    [ -e "$state/munge/munge.key" ] || mungekey --create --keyfile="$state/munge/munge.key"
    munged --key-file="$state/munge/munge.key" --socket="$socket" \
        --pid-file="$state/munge/munged.pid" --log-file="$state/munge/munged.log" \
        --seed-file="$state/munge/munged.seed" ||
        fail_with_log "munged did not start" "$state/munge/munged.log"
    munge --socket="$socket" --no-input | unmunge --socket="$socket" >/dev/null ||
        fail_with_log "munge credentials do not round-trip" "$state/munge/munged.log"
}

write_conf() {
    local host node
    host=$(hostname -s)
    # The node as slurmd sees the local host (CPUs, sockets, cores, threads, memory), so the
    # configured node never exceeds the real one (which would drain it).
    node=$(slurmd -C | head -n 1)
    case $node in NodeName=*) ;; *) die "unexpected 'slurmd -C' output: $node" ;; esac
    mkdir -p "$state/ctld" "$state/spool" "$state/log"
    cat >"$conf" <<EOF
# Single-node cluster written by tests/workflow/slurm_single_node.sh
ClusterName=cardiocal
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$socket
StateSaveLocation=$state/ctld
SlurmdSpoolDir=$state/spool
SlurmctldPidFile=$state/slurmctld.pid
SlurmdPidFile=$state/slurmd.pid
SlurmctldLogFile=$state/log/slurmctld.log
SlurmdLogFile=$state/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
MailProg=/bin/true
# No cgroups (no systemd here): track job processes through /proc, no task binding.
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
JobContainerType=job_container/none
# No slurmdbd: no accounting; finished jobs stay in squeue --states=all for MinJobAge seconds.
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MinJobAge=300
MpiDefault=none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
ReturnToService=2
$node NodeAddr=127.0.0.1 State=UNKNOWN
PartitionName=main Nodes=ALL Default=YES MaxTime=INFINITE State=UP
EOF
}

alive() { [ -s "$1" ] && kill -0 "$(cat "$1")" 2>/dev/null; }

wait_for_idle_node() {
    local start=$SECONDS node_state=""
    while [ $((SECONDS - start)) -lt 60 ]; do
        if [ $((SECONDS - start)) -ge 3 ]; then # the daemons write their pid files once up
            alive "$state/slurmctld.pid" || fail_with_log "slurmctld exited" "$state/log/slurmctld.log"
            alive "$state/slurmd.pid" || fail_with_log "slurmd exited" "$state/log/slurmd.log"
        fi
        node_state=$(SLURM_CONF=$conf timeout 5 sinfo --noheader --Node --format=%T 2>/dev/null | head -n 1 || true)
        case $node_state in
            idle | mixed | allocated) return 0 ;;
        esac
        sleep 1
    done
    echo "slurm_single_node.sh: node not idle after 60 s (state: '${node_state:-none}')" >&2
    tail -n 20 "$state/log/slurmctld.log" >&2 2>/dev/null || true
    fail_with_log "slurmd did not register" "$state/log/slurmd.log"
}

stop_pid() {
    local pidfile=$1 name=$2 pid
    [ -s "$pidfile" ] || return 0
    pid=$(cat "$pidfile")
    kill -0 "$pid" 2>/dev/null || { rm -f "$pidfile"; return 0; }
    kill -TERM "$pid"
    for _ in $(seq 1 50); do
        kill -0 "$pid" 2>/dev/null || { rm -f "$pidfile"; return 0; }
        sleep 0.2
    done
    echo "slurm_single_node.sh: $name (pid $pid) ignored SIGTERM for 10 s; sending SIGKILL" >&2
    kill -KILL "$pid" 2>/dev/null || true
    rm -f "$pidfile"
}

default_conf=/etc/slurm/slurm.conf

link_default_conf() {
    if [ -L "$default_conf" ] && [ ! -e "$default_conf" ]; then
        rm -f "$default_conf" # dangling: left by a run that was killed before its stop
    fi
    [ ! -e "$default_conf" ] ||
        die "$default_conf exists (-> $(realpath "$default_conf")); refusing to replace another Slurm configuration"
    mkdir -p "$(dirname "$default_conf")"
    ln -s "$conf" "$default_conf"
}

unlink_default_conf() {
    if [ -L "$default_conf" ] && [ "$(readlink "$default_conf")" = "$conf" ]; then
        rm -f "$default_conf"
    fi
}

case $action in
    start)
        install_if_missing
        mkdir -p "$state"
        start_munge
        write_conf
        link_default_conf
        SLURM_CONF=$conf slurmctld -f "$conf" ||
            fail_with_log "slurmctld did not start" "$state/log/slurmctld.log"
        SLURM_CONF=$conf slurmd -f "$conf" ||
            fail_with_log "slurmd did not start" "$state/log/slurmd.log"
        wait_for_idle_node
        echo "single-node Slurm is up: $default_conf -> $conf"
        ;;
    stop)
        if alive "$state/slurmctld.pid"; then
            SLURM_CONF=$conf timeout 20 scancel --user="$(id -un)" 2>/dev/null || true
        fi
        stop_pid "$state/slurmd.pid" slurmd
        stop_pid "$state/slurmctld.pid" slurmctld
        stop_pid "$state/munge/munged.pid" munged
        unlink_default_conf
        ;;
    *) die "unknown action '$action' (start|stop)" ;;
esac
