#!/usr/bin/env bash
# End-to-end Slurm test on this machine: install Debian's slurmctld, slurmd and munge, start a
# one-node cluster by hand (no systemd here), submit a small Table 3 study as a 3-shard job array
# plus a merge job (--dependency=afterok), check that the merged results equal a local run in every
# column but the wall-clock ones, and stop the daemons it started.
#   scripts/slurm/smoke.sh [SEEDS]        (default 60 seeds per variant; needs root)
set -euo pipefail
cd "$(dirname "$0")/../.."
seeds="${1:-60}"
shards=3
work="$(mktemp -d /tmp/ftql-slurm-smoke.XXXXXX)"
chmod 755 "$work"
log() { printf '[smoke] %s\n' "$*"; }

if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
    log "installing slurmctld slurmd slurm-client munge (Debian packages)"
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    apt-get install -y -qq slurmctld slurmd slurm-client munge >/dev/null
fi

log "building ftql"
cargo build --release --quiet
ftql="$PWD/target/release/ftql"

host="$(hostname -s)"
cpus="$(nproc)"
mem=$(( $(awk '/MemTotal/ {print $2}' /proc/meminfo) / 1024 / 2 ))
conf="$work/slurm.conf"
mkdir -p "$work/state" "$work/spool" "$work/log"
cat > "$conf" <<CONF
ClusterName=ftqlsmoke
SlurmctldHost=$host(127.0.0.1)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
MpiDefault=none
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/log/slurmctld.log
SlurmdLogFile=$work/log/slurmd.log
SlurmctldPort=16817
SlurmdPort=16818
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=smoke Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF="$conf"

started_munge=0
stop_pid() {
    # TERM, then up to 10 s for a clean exit, then KILL.
    local pid="$1"
    kill "$pid" 2>/dev/null || return 0
    for _ in $(seq 1 100); do kill -0 "$pid" 2>/dev/null || return 0; sleep 0.1; done
    kill -9 "$pid" 2>/dev/null || true
}
cleanup() {
    log "stopping the daemons this script started"
    for f in "$work/slurmd.pid" "$work/slurmctld.pid"; do
        [ -f "$f" ] && stop_pid "$(cat "$f")"
    done
    if [ "$started_munge" = 1 ] && [ -f /run/munge/munged.pid ]; then
        stop_pid "$(cat /run/munge/munged.pid)"
    fi
    return 0
}
trap cleanup EXIT

if ! pgrep -x munged >/dev/null; then
    log "starting munged"
    mkdir -p /etc/munge /run/munge /var/lib/munge /var/log/munge
    [ -s /etc/munge/munge.key ] || dd if=/dev/urandom of=/etc/munge/munge.key bs=1024 count=1 status=none
    chown -R munge:munge /etc/munge /run/munge /var/lib/munge /var/log/munge
    chmod 0700 /etc/munge /var/lib/munge /var/log/munge
    chmod 0400 /etc/munge/munge.key
    chmod 0755 /run/munge
    runuser -u munge -- /usr/sbin/munged
    started_munge=1
fi

log "starting slurmctld and slurmd"
slurmctld -f "$conf"
slurmd -f "$conf"
for _ in $(seq 1 60); do
    state="$(sinfo -h -o %T 2>/dev/null | head -1 || true)"
    case "$state" in idle*|mixed*|allocated*) break ;; esac
    sleep 1
done
sinfo

out="$work/cluster"
log "submitting Table 3, $seeds seeds per variant, as $shards shards + merge"
SBATCH_ARGS="--cpus-per-task=1" FTQL="$ftql" scripts/slurm/submit.sh "$out" "$shards" "$seeds"
for _ in $(seq 1 600); do
    [ -f "$out/merged/table3.md" ] && break
    if [ -z "$(squeue -h 2>/dev/null)" ] && [ ! -f "$out/merged/table3.md" ]; then
        sleep 2
        [ -f "$out/merged/table3.md" ] || { log "jobs ended without a merged result"; cat "$out"/*.out || true; exit 1; }
    fi
    sleep 1
done
[ -f "$out/merged/table3.md" ] || { log "timed out"; squeue; exit 1; }
log "job outputs:"
tail -n 2 "$out"/ftql-*.out

log "local run for comparison"
"$ftql" table3 --seeds "$seeds" --out "$work/local" > /dev/null
# Every column but the execution ones: the wall clock and the learners that shared it (a shard's
# batch groups are not the whole run's).
strip_runs() {
    awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) drop[i] = ($i == "wall_ns_to_first_success" || $i == "group_lanes") }
             { out = ""; for (i = 1; i <= NF; i++) if (!drop[i]) out = out (out == "" ? "" : ",") $i; print out }' "$1"
}
strip_table() { grep -v wall_ns "$1"; }
if cmp -s <(strip_runs "$work/local/runs.csv") <(strip_runs "$out/merged/runs.csv") &&
   cmp -s <(strip_table "$work/local/table3.csv") <(strip_table "$out/merged/table3.csv"); then
    log "PASS: the merged cluster result equals the local run ($(($(wc -l < "$out/merged/runs.csv") - 1)) runs, every column but the wall clock and group lanes)"
else
    log "FAIL: the merged result differs from the local run"
    diff <(strip_runs "$work/local/runs.csv") <(strip_runs "$out/merged/runs.csv") | head
    exit 1
fi
