#!/usr/bin/env bash
# Fuzz ftql's input parsers with cargo-fuzz (libFuzzer + AddressSanitizer).
#
#   scripts/fuzz.sh [SECONDS_PER_TARGET] [TARGET...]      (default 600 s, every target)
#
# Targets (fuzz/fuzz_targets/): study_file, actions, grid_shard, chunk_manifest. Seed corpora are
# committed in fuzz/corpus/<target>/ (read only); what libFuzzer finds goes to fuzz/work/<target>/. A crash leaves its input
# in fuzz/artifacts/<target>/: turn it into a regression test in tests/fuzz_regressions.rs.
#
# cargo-fuzz needs nightly-only flags (-Z sanitizer); this machine has one stable toolchain, so the
# script sets RUSTC_BOOTSTRAP=1 for the fuzz build only. Installs cargo-fuzz from crates.io if
# missing. Not part of CI (the regression tests are).
set -euo pipefail
cd "$(dirname "$0")/.."
secs=${1:-600}
[ $# -gt 0 ] && shift
targets=("$@")
[ ${#targets[@]} -eq 0 ] && targets=(study_file actions grid_shard chunk_manifest)
command -v cargo-fuzz >/dev/null || cargo install --locked cargo-fuzz
cd fuzz
export RUSTC_BOOTSTRAP=1
cargo fuzz build -O
for t in "${targets[@]}"; do
    echo "== $t: ${secs} s" >&2
    mkdir -p "work/$t" "artifacts/$t"
    # -print_final_stats prints the executions and the time; exit code != 0 means a crash was found.
    cargo fuzz run -O "$t" "work/$t" "corpus/$t" -- -max_total_time="$secs" -print_final_stats=1 -timeout=10 \
        -rss_limit_mb=4096 2>&1 | tee "artifacts/$t.log" | grep -E "stat::|Done|SUMMARY|crash|timeout" || true
done
