#!/usr/bin/env bash
# Submit an ftql study as a Slurm job array (one shard per task) plus a merge job that runs when
# every shard succeeded.
#   scripts/slurm/submit.sh OUT_DIR [SHARDS] [SEEDS] [STUDY...]
#   scripts/slurm/submit.sh /scratch/t3 16 100000                     # Table 3, 100k seeds, 16 shards
#   scripts/slurm/submit.sh /scratch/amb 8 2000 study --config studies/ambiguities.toml
# FTQL defaults to ./target/release/ftql; extra sbatch options go in SBATCH_ARGS.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
out="$(realpath -m "${1:?usage: submit.sh OUT_DIR [SHARDS] [SEEDS] [STUDY...]}")"
shards="${2:-8}"
seeds="${3:-10000}"
shift $(( $# < 3 ? $# : 3 ))
study="${*:-table3}"
ftql="$(realpath "${FTQL:-./target/release/ftql}")"
mkdir -p "$out"
env="ALL,FTQL=$ftql,OUT=$out,SEEDS=$seeds,SHARDS=$shards,STUDY=$study"
# shellcheck disable=SC2086
array=$(sbatch --parsable ${SBATCH_ARGS:-} --chdir="$out" --array="0-$((shards - 1))" --export="$env" "$here/table3.sbatch")
# shellcheck disable=SC2086
merge=$(sbatch --parsable ${SBATCH_ARGS:-} --chdir="$out" --dependency="afterok:${array%%;*}" --export="$env" "$here/merge.sbatch")
echo "array job ${array%%;*} ($shards shards), merge job ${merge%%;*} -> $out/merged"
