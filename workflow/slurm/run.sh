#!/usr/bin/env bash
# The split study on a real Slurm cluster of one node: this machine, 2 CPUs. As root: installs
# Debian's slurm-wlm and munge if missing, starts munged (if none answers), slurmctld and slurmd
# with a minimal slurm.conf written into a state folder, submits the study's plan through
# workflow/Snakefile with Snakemake's Slurm executor (each job an sbatch job of 1 CPU, the merge
# on the submitting host), then compares with one process (workflow/compare.py, `check`), and
# stops the daemons it started.
#   sudo bash workflow/slurm/run.sh [CASE [RESOLUTIONS]]     (default: slab 30,60)
# Needs target/release/elpmp-bench. The state folder is $ELPMP_SLURM_STATE (default
# /tmp/elpmp-slurm); the slurmctld and slurmd logs stay there. The configuration goes to
# /etc/slurm/slurm.conf, where every Slurm command finds it (the job steps Snakemake starts
# inside a job clear SLURM_* variables, SLURM_CONF too); a slurm.conf this script did not write
# is never replaced, and the one it wrote is removed at the end.
set -euo pipefail
cd "$(dirname "$0")/../.."
case="${1:-slab}"
resolutions="${2:-30,60}"
bin=target/release/elpmp-bench
state="${ELPMP_SLURM_STATE:-/tmp/elpmp-slurm}"
now() { date +%s.%N; }
secs() { awk -v a="$1" -v b="$2" 'BEGIN { printf "%.2f", b - a }'; }

[ "$(id -u)" -eq 0 ] || { echo "slurm/run.sh: run as root (it installs and starts daemons)" >&2; exit 2; }
[ -x "$bin" ] || { echo "slurm/run.sh: no $bin: cargo build --release first" >&2; exit 2; }
t_start=$(now)
if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
    apt-get update -q && DEBIAN_FRONTEND=noninteractive apt-get install -y -q slurm-wlm munge
fi
bash workflow/setup.sh

conf=/etc/slurm/slurm.conf
marker="# written by elpmp-bench workflow/slurm/run.sh"
started=()
# stop what this script started, by the pids its daemons wrote, and wait until they are gone
stop() {
    local pids=()
    for f in "$state/slurmd.pid" "$state/slurmctld.pid"; do
        [ -s "$f" ] && pids+=("$(cat "$f")")
    done
    if [[ " ${started[*]} " == *" munged "* ]] && [ -s /run/munge/munged.pid ]; then
        pids+=("$(cat /run/munge/munged.pid)")
    fi
    for p in "${pids[@]}"; do
        kill "$p" 2>/dev/null || true
    done
    for _ in $(seq 30); do
        local alive=0
        for p in "${pids[@]}"; do kill -0 "$p" 2>/dev/null && alive=1; done
        [ "$alive" -eq 0 ] && break
        sleep 1
    done
    grep -qxF "$marker" "$conf" 2>/dev/null && rm -f "$conf"
}
trap stop EXIT

# munge: the key, then the daemon (as user munge) unless one already answers
if ! munge -n </dev/null >/dev/null 2>&1; then
    [ -s /etc/munge/munge.key ] || mungekey --create --keyfile=/etc/munge/munge.key
    chown munge:munge /etc/munge/munge.key && chmod 400 /etc/munge/munge.key
    install -d -o munge -g munge -m 755 /run/munge
    runuser -u munge -- /usr/sbin/munged
    started+=(munged)
fi

if pgrep -x slurmctld >/dev/null || pgrep -x slurmd >/dev/null; then
    echo "slurm/run.sh: a slurmctld or slurmd is already running on this machine: not starting another" >&2
    exit 2
fi
host=$(hostname -s)
rm -rf "$state" && mkdir -p "$state/ctld" "$state/d"
if [ -e "$conf" ] && ! grep -qxF "$marker" "$conf"; then
    echo "slurm/run.sh: $conf exists and is not this script's: not replacing it" >&2
    exit 2
fi
mkdir -p /etc/slurm
cat >"$conf" <<CONF
$marker
ClusterName=elpmp
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
StateSaveLocation=$state/ctld
SlurmdSpoolDir=$state/d
SlurmctldPidFile=$state/slurmctld.pid
SlurmdPidFile=$state/slurmd.pid
SlurmctldLogFile=$state/slurmctld.log
SlurmdLogFile=$state/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU_Memory
MpiDefault=none
ReturnToService=2
# finished jobs stay visible to squeue, which Snakemake polls
MinJobAge=600
NodeName=$host NodeAddr=127.0.0.1 CPUs=2 RealMemory=4000 State=UNKNOWN
PartitionName=main Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF

slurmctld
slurmd
for _ in $(seq 60); do
    [ "$(sinfo -h -N -o %t 2>/dev/null)" = "idle" ] && break
    sleep 1
done
sinfo -N -o "%N %t %c %m" | sed 's/^/slurm: /'
[ "$(sinfo -h -N -o %t)" = "idle" ] || { echo "slurm/run.sh: the node did not come up; see $state/slurmd.log" >&2; exit 1; }
t_up=$(now)

tmp=$(mktemp -d)
"$bin" study "$case" --resolutions "$resolutions" --out "$tmp/single" >/dev/null
t_single=$(now)
timeout 900 workflow/.venv/bin/snakemake -s workflow/Snakefile --executor slurm --jobs 2 --latency-wait 5 \
    --slurm-no-account --slurm-status-command squeue \
    --slurm-init-seconds-before-status-checks 1 --seconds-between-status-checks 1 \
    --default-resources slurm_partition=main mem_mb=500 runtime=30 \
    --config case="$case" resolutions="$resolutions" parts="$tmp/parts" out="$tmp/merged" \
    >"$tmp/snakemake.log" 2>&1 || { tail -40 "$tmp/snakemake.log" >&2; exit 1; }
t_slurm=$(now)
grep -cE "Submitted batch job|submitted to slurm|Job .* has been submitted" "$tmp/snakemake.log" | sed 's/^/slurm: submissions logged: /' || true

python3 workflow/compare.py "$tmp/single" "$tmp/merged"
set +e
"$bin" check "$case" --from "$tmp/single" >"$tmp/check-single.txt"; rc_single=$?
"$bin" check "$case" --from "$tmp/merged" >"$tmp/check-merged.txt"; rc_merged=$?
set -e
if [ "$rc_single" -ne "$rc_merged" ] || ! cmp -s "$tmp/check-single.txt" "$tmp/check-merged.txt"; then
    echo "slurm: check verdicts differ (single exit $rc_single, merged exit $rc_merged)" >&2
    exit 1
fi
echo "slurm: check verdicts the same (exit $rc_single)"
echo "slurm: $case at $resolutions: cluster up in $(secs "$t_start" "$t_up") s; one process $(secs "$t_up" "$t_single") s;" \
    "through Slurm, $(ls "$tmp/parts" | wc -l) jobs on 2 CPUs, $(secs "$t_single" "$t_slurm") s"
rm -rf "$tmp"
