#!/usr/bin/env bash
# A geokeep grid on Slurm: one job array that runs one shard per task, then one merge job.
#
#   jid=$(sbatch --parsable --array=1-8 scripts/slurm/grid.sbatch SPEC.toml DIR)
#   sbatch --dependency=afterok:$jid --kill-on-invalid-dep=yes scripts/slurm/grid.sbatch SPEC.toml DIR
#
# As an array task (SLURM_ARRAY_TASK_ID set) it runs `geokeep grid run SPEC --out DIR --shard
# slurm`: task K of an array submitted with --array=1-N runs shard K/N, with as many worker
# threads as --cpus-per-task. Outside an array it runs `geokeep grid merge DIR`, which checks
# that every cell is finished and writes DIR/grid.csv and DIR/report.md. DIR must be on a file
# system that every node sees; relative paths are relative to the submission directory.
# GEOKEEP names the binary (default: geokeep on the PATH).
#
#SBATCH --job-name=geokeep-grid
#SBATCH --cpus-per-task=1
#SBATCH --output=geokeep-grid-%j.out
set -euo pipefail

if [ $# -ne 2 ]; then
  echo "usage: sbatch [--array=1-N] grid.sbatch SPEC.toml DIR" >&2
  exit 2
fi
spec=$1
dir=$2
geokeep=${GEOKEEP:-geokeep}

if [ -n "${SLURM_ARRAY_TASK_ID:-}" ]; then
  exec "$geokeep" grid run "$spec" --out "$dir" --shard slurm
else
  exec "$geokeep" grid merge "$dir"
fi
