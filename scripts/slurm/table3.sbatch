#!/usr/bin/env bash
# One shard of an ftql study per array task. Submit with scripts/slurm/submit.sh, or by hand:
#   sbatch --array=0-7 --export=ALL,FTQL=$PWD/target/cpu-v3/release/ftql,OUT=$PWD/results/t3-cluster,SEEDS=100000 \
#          scripts/slurm/table3.sbatch
# Environment:
#   FTQL        the ftql binary for the nodes' CPUs: target/cpu-v3/release/ftql (scripts/build_levels.sh v3)
#               for any AVX2/FMA node, target/cpu-portable/... for older ones; target/release/ftql
#               (target-cpu=native) only when the nodes have the build machine's CPU. A build that does
#               not fit stops with exit 2 naming the missing features (not SIGILL).
#   OUT         study folder; shard I goes to $OUT/shard-I
#   SEEDS       seeds per variant (default 10000)
#   STUDY       "table3" (default) or "study --config FILE.toml"
#   SHARDS      number of shards (default: the array size)
#SBATCH --job-name=ftql-shard
#SBATCH --cpus-per-task=2
#SBATCH --output=ftql-shard-%A_%a.out
set -euo pipefail
: "${FTQL:?set FTQL to the ftql binary}" "${OUT:?set OUT to the study folder}"
# rayon reads RAYON_NUM_THREADS: one worker per CPU Slurm gave the task.
export RAYON_NUM_THREADS="${SLURM_CPUS_PER_TASK:-1}"
n="${SHARDS:-${SLURM_ARRAY_TASK_COUNT:?run as a job array, or set SHARDS}}"
i="${SLURM_ARRAY_TASK_ID:?run as a job array}"
dir="$OUT/shard-$i"
resume=()
# A requeued or restarted task finishes the chunks it already wrote.
[ -f "$dir/study.json" ] && resume=(--resume)
# shellcheck disable=SC2086
exec "$FTQL" ${STUDY:-table3} --seeds "${SEEDS:-10000}" --shard "$i/$n" --out "$dir" "${resume[@]}"
