#!/usr/bin/env bash
# Builds ftql for an x86-64 CPU level, each into its own target directory, so that a binary can
# travel to machines other than the one that built it:
#
#   native    -C target-cpu=native (.cargo/config.toml, `cargo build --release`): this machine's
#             CPU and newer ones like it; the fastest here.           target/release/ftql
#   v3        -C target-cpu=x86-64-v3: any CPU with AVX2, FMA, BMI1/2 (Intel Haswell 2013, AMD
#             Zen 2015 and later): the build for a cluster.            target/cpu-v3/release/ftql
#   portable  -C target-cpu=x86-64: any x86-64 CPU (SSE2).           target/cpu-portable/release/ftql
#
# Every build gives the same results bit for bit (tests/builds.rs); each checks at start-up that
# the CPU has what it was compiled for (src/cpu.rs) and stops with exit code 2 otherwise.
#
# usage: scripts/build_levels.sh [LEVEL...]      build the levels (default: v3 portable)
#        scripts/build_levels.sh --print-env     FTQL_BUILDS for tests/builds.rs, of the built ones
#        scripts/build_levels.sh --flags LEVEL   the RUSTFLAGS of LEVEL (for maturin, say)
set -euo pipefail
cd "$(dirname "$0")/.."

flags() {
  case "$1" in
    native) echo "-C target-cpu=native" ;;
    v3) echo "-C target-cpu=x86-64-v3" ;;
    portable) echo "-C target-cpu=x86-64" ;;
    *) echo "error: unknown level '$1': allowed are native, v3, portable" >&2; exit 2 ;;
  esac
}
dir() { if [ "$1" = native ]; then echo target; else echo "target/cpu-$1"; fi; }
cpu() { case "$1" in v3) echo x86-64-v3 ;; portable) echo x86-64 ;; *) echo "$1" ;; esac; }

case "${1:-}" in
  --print-env)
    out=()
    for level in v3 portable; do
      bin="$PWD/$(dir $level)/release/ftql"
      [ -x "$bin" ] && out+=("$(cpu $level)=$bin")
    done
    (IFS=,; echo "${out[*]}")
    exit 0 ;;
  --flags)
    flags "${2:?usage: --flags LEVEL}"
    exit 0 ;;
  -h|--help)
    sed -n '2,17p' "$0" | sed 's/^# \{0,1\}//'
    exit 0 ;;
esac

levels=("$@")
[ ${#levels[@]} -gt 0 ] || levels=(v3 portable)
for level in "${levels[@]}"; do
  f=$(flags "$level")
  echo "building $level ($f) into $(dir "$level")/release/ftql" >&2
  RUSTFLAGS="$f" cargo build --locked --release --bin ftql --target-dir "$(dir "$level")"
done
