#!/bin/bash
# A swarmfind sweep as a Slurm job array: array task K runs shard K of N into
# $OUT/shard-K; a second job, started only when every task has succeeded,
# merges the shards into $OUT/merged (sweep.csv, sweep.json, aggregate.csv).
#
# Submit from the repository (or wherever the sweep file's relative `base` resolves):
#
#   export SWEEP=scenarios/sweep_fig8_9.toml OUT=/scratch/$USER/sweep_fig8_9 SHARDS=8
#   jobid=$(sbatch --parsable --array=1-$SHARDS --export=ALL deploy/slurm/sweep.sbatch)
#   sbatch --dependency=afterok:$jobid --export=ALL,MERGE=1 deploy/slurm/sweep.sbatch
#
# The array must be 1-$SHARDS (the shard K is the task id). $OUT must be on a
# file system every node sees. Extra flags for `swarmfind sweep` (e.g.
# `--backend ideal`, `--keep-runs`, `--checkpoint-every 60`) go in SWEEP_ARGS.
#
# Preemption and time limits: Slurm sends SIGTERM to this script 120 s before
# it kills the task (--signal=B:TERM@120), or whenever the task is preempted
# or `scancel --batch --signal=TERM`ed. The script passes it on to swarmfind,
# whose runs in flight finish their step and write their checkpoints; swarmfind
# then exits with code 75 (interrupted, resumable), and the script requeues the
# task, which resumes those runs from their checkpoints and runs only what is
# missing. A task that fails otherwise can simply be run again, the same way.
# A run that fails inside the sweep is a row with its status, not a failed
# task. With --array=1-N%M at most M shards run at once.
#
#SBATCH --job-name=swarmfind-sweep
#SBATCH --cpus-per-task=4
#SBATCH --mem-per-cpu=1G
#SBATCH --time=04:00:00
#SBATCH --output=%x-%A_%a.out
#SBATCH --open-mode=append
#SBATCH --signal=B:TERM@120
#SBATCH --requeue

set -euo pipefail

: "${OUT:?set OUT to the output directory of the sweep}"
: "${SHARDS:?set SHARDS to the number of shards N (the array is 1-N)}"
SWARMFIND=${SWARMFIND:-swarmfind}

if [[ -n "${MERGE:-}" ]]; then
    dirs=()
    for ((k = 1; k <= SHARDS; k++)); do
        dirs+=("$OUT/shard-$k")
    done
    exec "$SWARMFIND" merge "$OUT/merged" "${dirs[@]}"
fi

: "${SWEEP:?set SWEEP to the sweep file}"
: "${SLURM_ARRAY_TASK_ID:?submit as a job array: sbatch --array=1-$SHARDS ...}"
K=$SLURM_ARRAY_TASK_ID
echo "swarmfind-sweep: shard $K/$SHARDS, attempt $((${SLURM_RESTART_COUNT:-0} + 1)), on $(hostname)"
# Not exec'd: this shell stays to pass the signal on and to requeue.
# shellcheck disable=SC2086 # SWEEP_ARGS holds several flags
"$SWARMFIND" sweep "$SWEEP" --out "$OUT/shard-$K" --shard "$K/$SHARDS" \
    --jobs "${SLURM_CPUS_PER_TASK:-1}" --quiet ${SWEEP_ARGS:-} &
child=$!
trap 'kill -TERM "$child" 2>/dev/null || true' TERM INT
rc=0
wait "$child" || rc=$?
if [ "$rc" -gt 128 ]; then
    # The trap cut the wait short; swarmfind is saving its runs: wait for its own exit.
    rc=0
    wait "$child" || rc=$?
fi
if [ "$rc" -eq 75 ]; then
    echo "swarmfind-sweep: shard $K interrupted, its runs in flight checkpointed; requeueing"
    scontrol requeue "$SLURM_JOB_ID"
    exit 0
fi
exit "$rc"
