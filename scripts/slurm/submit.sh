#!/usr/bin/env bash
# Submit an ftql study as a Slurm job array (one shard per task) plus a merge job that runs when
# every shard succeeded.
#   scripts/slurm/submit.sh OUT_DIR [SHARDS] [SEEDS] [STUDY...]
#   scripts/slurm/submit.sh /scratch/t3 16 100000                     # Table 3, 100k seeds, 16 shards
#   scripts/slurm/submit.sh /scratch/amb 8 2000 study --config studies/ambiguities.toml
# Which build: the compute nodes need a binary for their CPUs, not the login node's. FTQL defaults
# to the x86-64-v3 build (scripts/build_levels.sh v3: any node with AVX2 and FMA, Haswell/Zen or
# later) when it exists, else to ./target/release/ftql (target-cpu=native: only for nodes with the
# login node's CPU). On older nodes use the portable build (scripts/build_levels.sh portable). A
# build that does not fit a node stops there with exit code 2 naming the missing CPU features,
# never with SIGILL. Results are bit-identical across builds. Extra sbatch options: SBATCH_ARGS.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
out="$(realpath -m "${1:?usage: submit.sh OUT_DIR [SHARDS] [SEEDS] [STUDY...]}")"
shards="${2:-8}"
seeds="${3:-10000}"
shift $(( $# < 3 ? $# : 3 ))
study="${*:-table3}"
default=./target/release/ftql
[ -x ./target/cpu-v3/release/ftql ] && default=./target/cpu-v3/release/ftql
ftql="$(realpath "${FTQL:-$default}")"
echo "ftql build: $ftql" >&2
mkdir -p "$out"
env="ALL,FTQL=$ftql,OUT=$out,SEEDS=$seeds,SHARDS=$shards,STUDY=$study"
# shellcheck disable=SC2086
array=$(sbatch --parsable ${SBATCH_ARGS:-} --chdir="$out" --array="0-$((shards - 1))" --export="$env" "$here/table3.sbatch")
# shellcheck disable=SC2086
merge=$(sbatch --parsable ${SBATCH_ARGS:-} --chdir="$out" --dependency="afterok:${array%%;*}" --export="$env" "$here/merge.sbatch")
echo "array job ${array%%;*} ($shards shards), merge job ${merge%%;*} -> $out/merged"
