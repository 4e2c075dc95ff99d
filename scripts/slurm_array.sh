#!/bin/bash
# A Slurm job array for `vibrobed experiment` without MPI: task i of n runs --shard i/n
# (trial k of the plan belongs to shard k mod n). Each task writes its own folder OUT/shard-i:
# a run holds its folder's lock for its whole life, so tasks sharing one folder would queue.
# Analyze them together with `vibrobed analyze OUT/shard-*/bags --out OUT/analysis`
# (docs/cluster.md). For one shared folder use MPI instead (rank 0 alone holds the lock).
#
# Submit (64 tasks of 1 core each, the paper's study):
#   sbatch --array=0-63 scripts/slurm_array.sh OUT [vibrobed experiment options...]
# e.g. sbatch --array=0-63 scripts/slurm_array.sh /scratch/$USER/paper --trials 100 --format h5md
# Resubmitting the same array resumes: finished trials (checksums in each shard's manifest)
# are skipped.
#SBATCH --job-name=vibrobed
#SBATCH --cpus-per-task=1
#SBATCH --time=02:00:00
#SBATCH --output=vibrobed-%A_%a.log
set -eo pipefail
OUT=${1:?usage: sbatch --array=0-(n-1) scripts/slurm_array.sh OUT [experiment options]}
shift
: "${SLURM_ARRAY_TASK_ID:?not a Slurm array task (submit with sbatch --array=0-63)}"
# The array's size: the highest task id + 1 (arrays start at 0: --array=0-63).
N=$((SLURM_ARRAY_TASK_MAX + 1))
I=$SLURM_ARRAY_TASK_ID
exec vibrobed experiment --shard "$I/$N" --jobs "${SLURM_CPUS_PER_TASK:-1}" \
  --out "$OUT/shard-$I" "$@"
