#!/usr/bin/env bash
# Interleaved `ftql bench` of several builds or settings, round by round, so that a comparison is
# made within the same state of a drifting machine (see results/throughput.md).
#
#   scripts/bench_interleaved.sh OUT.csv ROUNDS "ENV ..." NAME=COMMAND [NAME=COMMAND ...]
#
# e.g. scripts/bench_interleaved.sh widths.csv 5 "mountaincar cartpole" \
#        x8="target/release/ftql bench --width x8" x4="target/release/ftql bench --width x4"
# Each COMMAND gets --reps 1 --threads 2 --env ENV --json appended. OUT.csv has one row per round,
# environment, build and workload: round,env,build,workload,threads_1,threads_2 (steps/s), which
# scripts/interleaved.py summarises.
set -euo pipefail
out=$1 rounds=$2 envs=$3
shift 3
echo "round,env,build,workload,threads_1,threads_2" > "$out.partial"
for r in $(seq 1 "$rounds"); do
  for e in $envs; do
    for spec in "$@"; do
      name=${spec%%=*} cmd=${spec#*=}
      $cmd --reps 1 --threads 2 --env "$e" --json | python3 -c '
import json, sys
r, e, b = sys.argv[1:4]
j = json.load(sys.stdin)
for w in ["scalar_env", "batch_env", "scalar_learner", "batch_learner"]:
    print(",".join([r, e, b, w, str(j[w]["threads_1"]), str(j[w]["threads_all"])]))
' "$r" "$e" "$name" >> "$out.partial"
    done
  done
done
mv "$out.partial" "$out"
