#!/bin/bash
#SBATCH --job-name=whatif-bits
#SBATCH --array=1-16
#SBATCH --cpus-per-task=4
#SBATCH --time=00:30:00
# One shard of a what-if sweep per array task: task K of N runs `--shard K/N` into
# $SHARDS/<scenario name>-K. Submit from the directory that holds scenarios/ (or set
# SCENARIO), then merge once every task has succeeded:
#
#   jobid=$(sbatch --parsable deploy/slurm/sweep-array.sh)
#   sbatch --dependency=afterok:$jobid deploy/slurm/merge.sh
#
# The array must be 1-N (N = SLURM_ARRAY_TASK_COUNT shards); sbatch's own flags override
# the lines above (`sbatch --array=1-64 --cpus-per-task=8 ...`). Settings, from the
# environment sbatch passes on to the job:
#   IMUBENCH  the binary                      [imubench on PATH]
#   SCENARIO  the sweep's scenario            [scenarios/whatif-bits.toml]
#   TRIALS    Monte-Carlo trials per setting  [1000]
#   SHARDS    where the shards go             [shards]
# A requeued (preempted, timed-out) task resumes its shard where it stopped.
set -euo pipefail
export RAYON_NUM_THREADS=${SLURM_CPUS_PER_TASK:-1}
scenario=${SCENARIO:-scenarios/whatif-bits.toml}
name=$(basename "$scenario" .toml)
"${IMUBENCH:-imubench}" sweep "$scenario" --trials "${TRIALS:-1000}" --quiet \
    --shard "${SLURM_ARRAY_TASK_ID}/${SLURM_ARRAY_TASK_COUNT}" \
    --out "${SHARDS:-shards}/${name}-${SLURM_ARRAY_TASK_ID}"
