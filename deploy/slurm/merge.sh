#!/bin/bash
#SBATCH --job-name=whatif-bits-merge
#SBATCH --cpus-per-task=1
#SBATCH --time=00:10:00
# Joins the shards of deploy/slurm/sweep-array.sh into the files of the whole sweep,
# $RESULTS/sweep-<scenario name>: run it after the array, with the same environment.
#
#   sbatch --dependency=afterok:<array job id> deploy/slurm/merge.sh
#
# `imubench merge` refuses shards of different sweeps, a (setting, trial) twice and one
# missing, so a partial array fails here instead of giving a short result.
#   IMUBENCH, SCENARIO, SHARDS  as for sweep-array.sh
#   RESULTS   where the merged sweep goes   [runs]
set -euo pipefail
scenario=${SCENARIO:-scenarios/whatif-bits.toml}
name=$(basename "$scenario" .toml)
shopt -s nullglob
shards=("${SHARDS:-shards}/${name}"-*)
if [ ${#shards[@]} -eq 0 ]; then
    echo "merge.sh: no shards ${SHARDS:-shards}/${name}-* to merge" >&2
    exit 2
fi
"${IMUBENCH:-imubench}" merge "${shards[@]}" --out "${RESULTS:-runs}/sweep-${name}" --force
