#!/usr/bin/env bash
# deploy/slurm/sweep.sbatch on a real, single-node Slurm on this machine: installs
# Debian's slurm-wlm and munge if missing, starts munged, slurmctld and slurmd on
# localhost with a configuration written here (in a scratch directory; /etc/slurm
# is not touched), submits the sweep as a job array of 3 shards plus the dependent
# merge job as the sbatch file's header says, waits for them (bounded), and checks
# that the merged sweep.csv equals an unsharded `swarmfind sweep` of the same sweep
# in every column but wall_seconds. Then preempts: a slower sweep's shard 2 is sent
# SIGTERM mid-run (`scancel --batch --signal=TERM`, as Slurm signals ahead of a
# kill); the task must checkpoint its run in flight, exit 75 and requeue itself,
# and its second attempt resume that run, with the merged table still equal to
# the unsharded one. Stops the daemons it started, by their pids.
# Fails loudly if Slurm cannot be had: it never passes without having run the jobs.
#
# Needs root (apt-get, munged as the munge user, slurmd). Environment:
#   SLURM_TIMEOUT  seconds to wait for the jobs (default 300)
#   SWEEP          the sweep file (default scenarios/sweep_fig8_9.toml: 12 short runs)
set -euo pipefail
cd "$(dirname "$0")/.."
REPO=$(pwd)

loud() {
    echo "################################################################" >&2
    echo "# slurm.sh: FAILED: $*" >&2
    echo "# The Slurm job array was NOT run to a verified result." >&2
    echo "################################################################" >&2
    exit 1
}

SHARDS=3
TIMEOUT=${SLURM_TIMEOUT:-300}
SWEEP_FILE=${SWEEP:-scenarios/sweep_fig8_9.toml}
[ -f "$SWEEP_FILE" ] || loud "no sweep file $SWEEP_FILE"

# 1. The packages.
if ! command -v slurmctld >/dev/null || ! command -v slurmd >/dev/null || ! command -v sbatch >/dev/null \
    || ! command -v munged >/dev/null; then
    echo "slurm.sh: installing Debian's slurm-wlm and munge with apt-get"
    if ! { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq slurm-wlm munge >/dev/null; }; then
        loud "cannot install slurm-wlm and munge with apt-get (are we root, is the Debian archive reachable?)"
    fi
fi
for c in slurmctld slurmd sbatch squeue sinfo munged munge unmunge; do
    command -v "$c" >/dev/null || loud "$c is still missing after apt-get install slurm-wlm munge"
done
[ "$(id -u)" = 0 ] || loud "must run as root (munged, slurmd)"

cargo build --release --bin swarmfind
BIN="${CARGO_TARGET_DIR:-target}/release/swarmfind"
case "$BIN" in /*) ;; *) BIN="$REPO/$BIN" ;; esac
[ -x "$BIN" ] || loud "no binary at $BIN"

WORK=$(mktemp -d /tmp/swarmfind-slurm.XXXXXX)
STARTED=()  # pid files of the daemons this script started
stop_daemons() {
    local i pidfile pid
    for ((i = ${#STARTED[@]} - 1; i >= 0; i--)); do
        pidfile=${STARTED[$i]}
        pid=$(cat "$pidfile" 2>/dev/null || true)
        if [ -n "$pid" ] && kill -0 "$pid" 2>/dev/null; then
            kill "$pid" 2>/dev/null || true
            for _ in $(seq 50); do
                kill -0 "$pid" 2>/dev/null || break
                sleep 0.1
            done
            kill -0 "$pid" 2>/dev/null && kill -9 "$pid" 2>/dev/null || true
            echo "slurm.sh: stopped $(basename "$pidfile" .pid) (pid $pid)"
        fi
    done
    rm -rf "$WORK"
}
trap stop_daemons EXIT

# 2. munged (shared with anything else using munge here: started only if none answers).
if munge -n 2>/dev/null | unmunge >/dev/null 2>&1; then
    echo "slurm.sh: munged is already running; using it"
else
    [ -f /etc/munge/munge.key ] || loud "/etc/munge/munge.key is missing (the munge package creates it)"
    mkdir -p /run/munge /var/lib/munge /var/log/munge
    chown -R munge: /etc/munge /run/munge /var/lib/munge /var/log/munge
    chmod 0700 /etc/munge
    rm -f /run/munge/munged.pid
    su -s /bin/sh munge -c /usr/sbin/munged || loud "munged does not start"
    STARTED+=(/run/munge/munged.pid)
    for _ in $(seq 50); do
        munge -n 2>/dev/null | unmunge >/dev/null 2>&1 && break
        sleep 0.1
    done
    munge -n | unmunge >/dev/null || loud "munged started but does not answer"
fi

# 3. slurmctld and slurmd, on a configuration of our own.
H=$(hostname -s)
export SLURM_CONF="$WORK/slurm.conf"
mkdir -p "$WORK/ctld" "$WORK/d" "$WORK/jobs"
cat >"$SLURM_CONF" <<EOF
ClusterName=swarmfindci
SlurmctldHost=$H
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
StateSaveLocation=$WORK/ctld
SlurmdSpoolDir=$WORK/d
SlurmctldPidFile=$WORK/slurmctld.pid
SlurmdPidFile=$WORK/slurmd.pid
SlurmctldLogFile=$WORK/slurmctld.log
SlurmdLogFile=$WORK/slurmd.log
ReturnToService=2
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
NodeName=$H CPUs=$(nproc) RealMemory=20000 State=UNKNOWN
PartitionName=ci Nodes=$H Default=YES MaxTime=INFINITE State=UP
EOF
if pgrep -x slurmctld >/dev/null; then
    loud "a slurmctld is already running on this machine; refusing to start a second one beside it"
fi
slurmctld -f "$SLURM_CONF" || loud "slurmctld does not start (see $WORK/slurmctld.log)"
STARTED+=("$WORK/slurmctld.pid")
slurmd -f "$SLURM_CONF" || loud "slurmd does not start (see $WORK/slurmd.log)"
STARTED+=("$WORK/slurmd.pid")
state=""
for _ in $(seq 60); do
    state=$(timeout 5 sinfo -h -N -o %t 2>/dev/null | head -1 || true)
    [ "$state" = idle ] && break
    sleep 1
done
if [ "$state" != idle ]; then
    tail -n 20 "$WORK/slurmctld.log" "$WORK/slurmd.log" >&2 || true
    loud "the node is '$state', not idle, after 60 s"
fi
echo "slurm.sh: Slurm $(sinfo -V | awk '{print $2}') up: node $H idle"

# 4. The job array and the merge job, as deploy/slurm/sweep.sbatch's header says.
# The only additions: --cpus-per-task=1 (the header asks 4 cores per task; the CI
# machine may have fewer) and the job logs in the scratch directory.
export SHARDS SWARMFIND="$BIN" SWEEP_ARGS="--backend ideal"
SBATCH=(sbatch --cpus-per-task=1 --output="$WORK/jobs/%x-%A_%a.out")
jobid="" mergeid=""
# Submits the sweep $SWEEP into $OUT: the array into $jobid, the merge job into $mergeid.
submit() {
    jobid=$("${SBATCH[@]}" --parsable --array=1-$SHARDS --export=ALL deploy/slurm/sweep.sbatch) \
        || loud "sbatch of the job array failed"
    mergeid=$("${SBATCH[@]}" --parsable --dependency=afterok:$jobid --export=ALL,MERGE=1 deploy/slurm/sweep.sbatch) \
        || loud "sbatch of the merge job failed"
    echo "slurm.sh: submitted array $jobid (shards 1-$SHARDS) and merge job $mergeid of $(basename "$SWEEP")"
}
# Ours are queued or running while squeue lists their (array) job ids; a squeue
# that fails or times out counts as "still there".
ours_queued() {
    local q
    q=$(timeout 10 squeue -h -o %F 2>/dev/null) || return 0
    grep -qxE "($jobid|$mergeid)" <<<"$q"
}
show_logs() {
    for f in "$WORK"/jobs/*.out; do
        [ -f "$f" ] && { echo "== $f" >&2; cat "$f" >&2; }
    done
}
# Waits (up to $TIMEOUT s) for the array and the merge job, and checks that they wrote their tables.
finish() {
    local deadline=$((SECONDS + TIMEOUT)) k
    while ours_queued; do
        if [ $SECONDS -ge $deadline ]; then
            squeue -j "$jobid,$mergeid" >&2 || true
            scancel "$jobid" "$mergeid" 2>/dev/null || true
            show_logs
            loud "the jobs did not finish within $TIMEOUT s"
        fi
        sleep 1
    done
    for k in $(seq $SHARDS); do
        [ -f "$OUT/shard-$k/sweep.csv" ] || { show_logs; loud "shard $k wrote no sweep.csv"; }
    done
    [ -f "$OUT/merged/sweep.csv" ] || { show_logs; loud "the merge job wrote no merged/sweep.csv"; }
    echo "slurm.sh: the merge job's log: $(cat "$WORK"/jobs/*-"$mergeid"_*.out 2>/dev/null | tail -1)"
}
export SWEEP="$REPO/$SWEEP_FILE" OUT="$WORK/sweep"
submit
finish

# 5. The merged table against an unsharded sweep of the same file (into $1).
same_as_unsharded() {
"$BIN" sweep "$SWEEP" --out "$1" --backend ideal --quiet
python3 - "$OUT/merged/sweep.csv" "$1/sweep.csv" <<'PY' || loud "the merged sweep.csv of $(basename "$SWEEP") differs from the unsharded one"
import csv, sys
def table(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header = rows[0]
    drop = header.index("wall_seconds")
    return [[c for i, c in enumerate(r) if i != drop] for r in rows], len(rows) - 1
merged, n = table(sys.argv[1])
whole, m = table(sys.argv[2])
if merged != whole:
    for a, b in zip(merged, whole):
        if a != b:
            print("merged:   ", a, "\nunsharded:", b, file=sys.stderr)
    print(f"{n} merged rows, {m} unsharded rows", file=sys.stderr)
    sys.exit(1)
print(f"slurm.sh: merged sweep.csv ({n} runs, {len(merged[0]) + 1} columns) equals the unsharded one but for wall_seconds")
PY
}
same_as_unsharded "$WORK/unsharded"

# 6. Preemption. Six runs of about two seconds each (1,024 robots, 120 s at dt
# 0.01), two per shard; shard 2 holds runs 1 and 4. Once its run 1 is under way,
# its batch shell gets SIGTERM, as from Slurm ahead of a time limit or preemption.
export SWEEP="$WORK/slow.toml" OUT="$WORK/preempt"
printf '%s\n' "base = \"$REPO/scenarios/bench_b_long_1k.toml\"" "seeds = [1, 2, 3, 4, 5, 6]" \
    "[grid]" "initial_jitter = [0.5]" "duration = [120.0]" >"$SWEEP"
submit
deadline=$((SECONDS + TIMEOUT))
until [ -f "$OUT/shard-2/runs/1/run.json" ]; do
    [ $SECONDS -lt $deadline ] || { show_logs; loud "shard 2 did not start its run 1 within $TIMEOUT s"; }
    sleep 0.1
done
sleep 0.5
scancel --batch --signal=TERM "${jobid}_2" || loud "scancel --batch --signal=TERM ${jobid}_2 failed"
echo "slurm.sh: sent SIGTERM to shard 2 (${jobid}_2) while its run 1 was under way"
signalled=$SECONDS
# Slurm holds a requeued job until 120 s after its requeue (its BeginTime); so
# as not to wait for that here, the requeued task is made eligible at once.
until timeout 10 scontrol show job "${jobid}_2" 2>/dev/null | grep -q "Restarts=[1-9]"; do
    [ $SECONDS -lt $deadline ] || { show_logs; loud "shard 2 was not requeued within $TIMEOUT s"; }
    sleep 0.2
done
if timeout 10 scontrol show job "${jobid}_2" | grep -q "JobState=PENDING"; then
    scontrol update JobId="${jobid}_2" StartTime=now || loud "cannot make the requeued shard 2 eligible now"
fi
finish
log=$(cat "$WORK"/jobs/*-"${jobid}"_2.out 2>/dev/null || true)
grep -q "requeueing" <<<"$log" || { show_logs; loud "shard 2 was not interrupted and requeued"; }
grep -q "attempt 2" <<<"$log" || { show_logs; loud "shard 2 did not run a second attempt"; }
resumed=$(grep -o "(resumed [0-9]*)" <<<"$log" | tail -1 | tr -dc 0-9)
[ "${resumed:-0}" -ge 1 ] || { show_logs; loud "shard 2's second attempt resumed no run from a checkpoint"; }
echo "slurm.sh: shard 2 was interrupted, requeued, and resumed $resumed run(s) from their checkpoints;" \
    "the jobs were done $((SECONDS - signalled)) s after the signal"
same_as_unsharded "$WORK/preempt-unsharded"
echo "slurm.sh: ok"
