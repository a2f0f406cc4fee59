#!/usr/bin/env bash
# Merge the shards of a study (run after the array with --dependency=afterok:<array job id>).
#SBATCH --job-name=ftql-merge
#SBATCH --cpus-per-task=1
#SBATCH --output=ftql-merge-%j.out
set -euo pipefail
: "${FTQL:?set FTQL to the ftql binary}" "${OUT:?set OUT to the study folder}"
exec "$FTQL" merge "$OUT"/shard-* --out "$OUT/merged"
