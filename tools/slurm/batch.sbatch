#!/bin/bash
# One shard of a uavcov batch per array task; merge the shards afterwards.
#   sbatch --array=1-N [--wait] tools/slurm/batch.sbatch BATCH.yaml OUT [UAVCOV]
#   build/uavcov batch merge OUT/shard-* --out OUT/merged
# BATCH.yaml and OUT are taken relative to the submission folder; UAVCOV (default
# build/uavcov there) must be the same build on every node (batch merge checks it).
#SBATCH --job-name=uavcov-batch
#SBATCH --cpus-per-task=2
#SBATCH --output=uavcov-batch-%A_%a.out
set -euo pipefail
cd "${SLURM_SUBMIT_DIR:-.}"
file=${1:?batch file}
out=${2:?output folder}
bin=${3:-build/uavcov}
i=${SLURM_ARRAY_TASK_ID:?submit as an array job: sbatch --array=1-N}
n=${SLURM_ARRAY_TASK_COUNT:?submit as an array job: sbatch --array=1-N}
exec "$bin" batch "$file" --shard "$i/$n" --jobs "${SLURM_CPUS_PER_TASK:-1}" --out "$out/shard-$i"
