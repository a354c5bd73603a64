#!/usr/bin/env bash
# `hra sweep --emit slurm` on a real Slurm (docs/sweeps.md): installs Debian's slurm-wlm and
# munge when they are missing, writes a single-node slurm.conf for this host (its CPUs and memory
# from `slurmd -C`; select/cons_tres, proctrack/linuxproc, task/none, no accounting), starts
# munged, slurmctld and slurmd without systemd, submits the 4-task array that `hra sweep --emit
# slurm` writes for a 2 × 2 grid of the tiny config, waits for it, checks that every run
# directory is complete, and stops the daemons it started. Run by .ci/run; needs root (or sudo).
#
# Usage: tests/slurm/sweep_on_slurm.sh PATH/TO/hra
set -euo pipefail
hra=$(realpath "${1:?usage: $0 PATH/TO/hra}")
root=$(cd "$(dirname "$0")/../.." && pwd)
work=$(mktemp -d /tmp/hra-slurm.XXXXXX)
sudo=""
if [ "$(id -u)" -ne 0 ]; then sudo="sudo"; fi

if ! command -v slurmctld >/dev/null || ! command -v slurmd >/dev/null || ! command -v munged >/dev/null; then
    export DEBIAN_FRONTEND=noninteractive
    $sudo apt-get install -y --no-install-recommends slurm-wlm munge ||
        { $sudo apt-get update && $sudo apt-get install -y --no-install-recommends slurm-wlm munge; }
fi

started=()
cleanup() {
    for pidfile in "${started[@]}"; do
        if [ -s "$pidfile" ]; then $sudo kill "$(cat "$pidfile")" 2>/dev/null || true; fi
    done
    sleep 1
    echo "slurm test: logs in $work/log"
}
trap cleanup EXIT

# munge: Debian's package creates /etc/munge/munge.key; make one if it did not.
if [ ! -s /etc/munge/munge.key ]; then
    $sudo mkdir -p /etc/munge
    $sudo dd if=/dev/urandom of=/etc/munge/munge.key bs=1024 count=1 status=none
    $sudo chmod 400 /etc/munge/munge.key
    $sudo chown munge:munge /etc/munge/munge.key 2>/dev/null || true
fi
$sudo mkdir -p /run/munge /var/log/munge /var/lib/munge
$sudo chown munge:munge /run/munge /var/log/munge /var/lib/munge 2>/dev/null || true
if ! munge -n >/dev/null 2>&1; then
    $sudo munged --force --pid-file=/run/munge/munged.pid
    started+=(/run/munge/munged.pid)
    for _ in $(seq 20); do munge -n >/dev/null 2>&1 && break; sleep 0.5; done
fi
munge -n | unmunge >/dev/null

host=$(hostname -s)
node=$(slurmd -C | head -1)
mkdir -p "$work/spool/ctld" "$work/spool/d" "$work/log" "$work/run"
cat > "$work/slurm.conf" <<CONF
ClusterName=hra-ci
SlurmctldHost=$host(127.0.0.1)
AuthType=auth/munge
SlurmUser=root
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
MpiDefault=none
ReturnToService=2
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
StateSaveLocation=$work/spool/ctld
SlurmdSpoolDir=$work/spool/d
SlurmctldPidFile=$work/run/slurmctld.pid
SlurmdPidFile=$work/run/slurmd.pid
SlurmctldLogFile=$work/log/slurmctld.log
SlurmdLogFile=$work/log/slurmd.log
$node NodeAddr=127.0.0.1 State=UNKNOWN
PartitionName=ci Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF=$work/slurm.conf
$sudo env SLURM_CONF="$SLURM_CONF" slurmctld -f "$SLURM_CONF"
started+=("$work/run/slurmctld.pid")
$sudo env SLURM_CONF="$SLURM_CONF" slurmd -f "$SLURM_CONF"
started+=("$work/run/slurmd.pid")
for _ in $(seq 60); do
    state=$(sinfo -h -N -o %t 2>/dev/null | head -1 || true)
    case "$state" in idle*|mix*|alloc*) break ;; esac
    sleep 1
done
sinfo

# The sweep: 2 seeds × 2 modes of the tiny config.
cat > "$work/sweep.json" <<SWEEP
{"base": "$root/configs/tiny/multiroom-ppo.json", "out": "$work/runs",
 "set": ["eval.episodes=2"],
 "grid": {"seed": [1, 2], "advantage.mode": ["ppo", "hra-avg"]},
 "slurm": {"cpus_per_task": 1, "time": "00:10:00"}}
SWEEP
(cd "$work" && "$hra" sweep "$work/sweep.json" --emit slurm "$work/slurm")
grep -q -- "--array=0-3" "$work/slurm/sweep.sbatch"
timeout 600 sbatch --wait "$work/slurm/sweep.sbatch"

complete=0
for dir in "$work"/runs/*; do
    if [ -s "$dir/summary.json" ] && [ -s "$dir/metrics.csv" ] && [ -s "$dir/config.json" ]; then
        complete=$((complete + 1))
    else
        echo "slurm test: incomplete run $dir"; ls -la "$dir" || true
    fi
done
cat "$work"/slurm/slurm-*.out | tail -n 8
if [ "$complete" -ne 4 ]; then
    echo "slurm test: FAILED, $complete of 4 run directories complete"
    exit 1
fi
echo "slurm test: passed, 4 of 4 array tasks trained their run directories"
