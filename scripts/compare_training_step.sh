#!/usr/bin/env bash
# The measurement behind the hand-written kernel (results/dqn/throughput.md): the DQN training
# step at the zoo's sizes (2 -> 256 -> 256 -> 3, batch 128) in ftql, PyTorch (one thread) and
# candle (one rayon thread), one after another in one run, plus `ftql bench --deep`'s zoo runs.
#
#   scripts/compare_training_step.sh [OUT_DIR]      (default results/dqn)
#
# PyTorch: set PYTHON to an interpreter with torch and numpy (default: python3). The candle side is
# its own package (compare/candle), built here on first use (a few minutes), outside ftql's build.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-results/dqn}
py=${PYTHON:-python3}
mkdir -p "$out"
cargo build --release --quiet
(cd compare/candle && cargo build --release --quiet)
echo "ftql bench --deep ..." >&2
./target/release/ftql bench --deep --json > "$out/bench-deep.json"
echo "PyTorch ..." >&2
"$py" scripts/bench_torch_step.py > "$out/torch-step.json"
echo "candle ..." >&2
RAYON_NUM_THREADS=1 compare/candle/target/release/ftql-compare-candle > "$out/candle-step.json"
"$py" - "$out" <<'PY'
import json, sys
d = sys.argv[1]
f = json.load(open(f"{d}/bench-deep.json"))
t = json.load(open(f"{d}/torch-step.json"))
c = json.load(open(f"{d}/candle-step.json"))
ours = f["train_steps_per_sec"]["median"]
print(f"training step, steps/s (median): ftql {ours:.0f}, PyTorch {t['median']:.0f} (1 thread, torch {t['torch']}), "
      f"candle {c['median']:.0f} (1 thread); ftql / PyTorch {ours / t['median']:.2f}x, ftql / candle {ours / c['median']:.2f}x")
print(f"ftql: {f['train_gflops']['median']:.1f} GFLOP/s = {100 * f['train_gflops']['median'] / f['peak_gflops']['median']:.1f}% of the "
      f"{f['peak_gflops']['median']:.1f} GFLOP/s FMA peak; zoo run {f['zoo_env_steps_per_sec_1']['median']:.0f} env steps/s on 1 thread, "
      f"{f['zoo_env_steps_per_sec_all']['median']:.0f} on {f['threads_all']}")
PY
