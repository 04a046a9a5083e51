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
# `--backend ideal`, `--keep-runs`) go in SWEEP_ARGS. A task that fails, or is
# preempted and requeued, can simply be run again: `swarmfind sweep` resumes
# in its directory and runs only what is missing. A run that fails inside the
# sweep is a row with its status, not a failed task. With --array=1-N%M at most
# M shards run at once.
#
#SBATCH --job-name=swarmfind-sweep
#SBATCH --cpus-per-task=4
#SBATCH --mem-per-cpu=1G
#SBATCH --time=04:00:00
#SBATCH --output=%x-%A_%a.out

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
# shellcheck disable=SC2086 # SWEEP_ARGS holds several flags
exec "$SWARMFIND" sweep "$SWEEP" --out "$OUT/shard-$K" --shard "$K/$SHARDS" \
    --jobs "${SLURM_CPUS_PER_TASK:-1}" --quiet ${SWEEP_ARGS:-}
