#!/usr/bin/env bash
# A single-node Slurm cluster on this machine, for trying `gkdem sweep
# --slurm` on a laptop and for the CI's Slurm tests.
#
#   sudo scripts/slurm-local.sh start      # prints the `export SLURM_CONF=…` to use
#   sudo scripts/slurm-local.sh status
#   sudo scripts/slurm-local.sh stop
#
# Needs the Debian packages slurmctld slurmd slurm-client munge (`install`
# fetches them with apt-get). Runs as root (SlurmUser=root) with every state
# and spool folder under one temporary directory ($GKDEM_SLURM_DIR, default
# /tmp/gkdem-slurm), so nothing outside it is changed except munge's key.
set -euo pipefail

DIR="${GKDEM_SLURM_DIR:-/tmp/gkdem-slurm}"
CONF="$DIR/slurm.conf"

die() { echo "slurm-local.sh: $*" >&2; exit 2; }

install_packages() {
    if command -v sbatch >/dev/null && command -v slurmctld >/dev/null \
        && command -v slurmd >/dev/null && command -v munged >/dev/null; then
        return
    fi
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq slurmctld slurmd slurm-client munge
}

write_conf() {
    local host cpus mem
    host="$(hostname -s)"
    cpus="$(nproc)"
    # Leave 1 GiB to the system; RealMemory is in MiB.
    mem=$(( $(awk '/MemTotal/ {print int($2/1024)}' /proc/meminfo) - 1024 ))
    mkdir -p "$DIR/state" "$DIR/spool" "$DIR/log" "$DIR/run"
    cat >"$CONF" <<EOF
ClusterName=gkdem-local
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
StateSaveLocation=$DIR/state
SlurmdSpoolDir=$DIR/spool
SlurmctldPidFile=$DIR/run/slurmctld.pid
SlurmdPidFile=$DIR/run/slurmd.pid
SlurmctldLogFile=$DIR/log/slurmctld.log
SlurmdLogFile=$DIR/log/slurmd.log
SchedulerType=sched/backfill
# Quick turnaround for tests: short waits between TERM and KILL.
KillWait=30
MinJobAge=30
MaxArraySize=10001
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
NodeName=$host CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=local Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
}

start_munge() {
    if pgrep -x munged >/dev/null; then return; fi
    mkdir -p /etc/munge /var/lib/munge /var/log/munge /run/munge
    if [ ! -s /etc/munge/munge.key ]; then
        dd if=/dev/urandom of=/etc/munge/munge.key bs=1024 count=1 status=none
    fi
    chown -R munge:munge /etc/munge /var/lib/munge /var/log/munge /run/munge 2>/dev/null || true
    chmod 0400 /etc/munge/munge.key
    if id munge >/dev/null 2>&1; then
        su -s /bin/sh munge -c /usr/sbin/munged 2>/dev/null || /usr/sbin/munged --force
    else
        /usr/sbin/munged --force
    fi
}

wait_for_sinfo() {
    for _ in $(seq 1 60); do
        if SLURM_CONF="$CONF" sinfo -h -o '%T' 2>/dev/null | grep -qE 'idle|mix|alloc'; then
            return 0
        fi
        sleep 0.5
    done
    echo "slurm-local.sh: the cluster did not answer within 30 s; logs in $DIR/log" >&2
    tail -n 20 "$DIR/log/slurmctld.log" "$DIR/log/slurmd.log" >&2 || true
    return 1
}

start() {
    [ "$(id -u)" = 0 ] || die "start needs root (SlurmUser=root); run it with sudo"
    install_packages
    write_conf
    start_munge
    if ! pgrep -x slurmctld >/dev/null; then
        SLURM_CONF="$CONF" slurmctld -f "$CONF"
    fi
    if ! pgrep -x slurmd >/dev/null; then
        SLURM_CONF="$CONF" slurmd -f "$CONF"
    fi
    wait_for_sinfo
    SLURM_CONF="$CONF" scontrol update nodename="$(hostname -s)" state=resume 2>/dev/null || true
    echo "export SLURM_CONF=$CONF"
}

stop() {
    pkill -x slurmd 2>/dev/null || true
    pkill -x slurmctld 2>/dev/null || true
    # Wait for them to exit, so a `start` right after starts fresh daemons.
    for _ in $(seq 1 40); do
        pgrep -x slurmd >/dev/null || pgrep -x slurmctld >/dev/null || break
        sleep 0.25
    done
    echo "stopped (state kept in $DIR; remove it to start afresh)"
}

case "${1:-}" in
    install) install_packages ;;
    start) start ;;
    stop) stop ;;
    status) SLURM_CONF="$CONF" sinfo ;;
    *) die "usage: slurm-local.sh install|start|status|stop" ;;
esac
