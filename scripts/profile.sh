#!/usr/bin/env bash
# CPU profile of a representative ftql workload.
#
#   scripts/profile.sh [perf|callgrind] [OUT_DIR] [-- FTQL ARGS...]
#
# perf (default): release build (target-cpu=native, line tables kept by [profile.release]), the
#   workload under `perf record -e cpu-clock --call-graph dwarf` (hardware counters are not
#   available on these VMs; cpu-clock is), then a flamegraph SVG via inferno (installed from
#   crates.io with `cargo install inferno` if missing), perf's own reports of the hottest symbols
#   and source lines (top-symbols.txt, top-lines.txt: a call graph) and a flat report of the
#   hottest ftql source lines (top-ftql-lines.txt, scripts/flat_lines.py: inlined frames charged
#   to the ftql line that called them, rayon frames stepped over).
# callgrind: instruction counts, repeatable whatever else the machine is doing. valgrind cannot
#   execute AVX-512, so this mode builds with -C target-cpu=x86-64-v3 (AVX2) into its own target
#   directory; counts are for that build.
#
# Default workload: Algorithm 1 on the batch engine, 256 seeds (callgrind: 16 seeds x 300
# episodes), one thread, so the profile shows the per-lane kernel rather than rayon.
set -euo pipefail
cd "$(dirname "$0")/.."

mode=${1:-perf}
[ $# -gt 0 ] && shift
out=${1:-target/profile}
[ $# -gt 0 ] && [ "$1" != "--" ] && shift
[ "${1:-}" = "--" ] && shift
mkdir -p "$out"

case "$mode" in
perf)
    args=("$@")
    [ ${#args[@]} -eq 0 ] && args=(run --seeds 256 --threads 1)
    command -v perf >/dev/null || { echo "perf not found: apt-get install linux-perf" >&2; exit 2; }
    if ! command -v inferno-flamegraph >/dev/null; then
        echo "installing inferno (flamegraph tools) from crates.io ..." >&2
        cargo install --quiet --locked inferno
    fi
    cargo build --release --quiet
    perf record -q -e cpu-clock -F 2000 --call-graph dwarf,16384 -o "$out/perf.data" \
        ./target/release/ftql "${args[@]}" > "$out/workload.txt"
    perf script -i "$out/perf.data" 2>/dev/null | inferno-collapse-perf > "$out/stacks.folded"
    inferno-flamegraph --title "ftql ${args[*]}" < "$out/stacks.folded" > "$out/flamegraph.svg"
    # (`head` closes the pipe early; that SIGPIPE is not an error.)
    { perf report -i "$out/perf.data" --stdio --no-children --sort symbol 2>/dev/null \
        | grep -v '^#' | grep '%' | head -25 > "$out/top-symbols.txt"; } || true
    { perf report -i "$out/perf.data" --stdio --no-children --sort srcline 2>/dev/null \
        | grep -v '^#' | grep '%' | head -40 > "$out/top-lines.txt"; } || true
    python3 scripts/flat_lines.py "$out/perf.data" target/release/ftql --title "ftql ${args[*]}" \
        > "$out/top-ftql-lines.txt"
    echo "workload: ftql ${args[*]}"
    tail -1 "$out/workload.txt"
    echo "wrote $out/flamegraph.svg, $out/top-symbols.txt, $out/top-lines.txt, $out/top-ftql-lines.txt"
    head -16 "$out/top-ftql-lines.txt" || true
    ;;
callgrind)
    args=("$@")
    [ ${#args[@]} -eq 0 ] && args=(run --seeds 16 --episodes 300 --threads 1)
    command -v valgrind >/dev/null || { echo "valgrind not found: apt-get install valgrind" >&2; exit 2; }
    RUSTFLAGS="-C target-cpu=x86-64-v3" CARGO_TARGET_DIR=target/callgrind cargo build --release --quiet
    valgrind --tool=callgrind --callgrind-out-file="$out/callgrind.out" \
        ./target/callgrind/release/ftql "${args[@]}" > "$out/workload.txt" 2> "$out/valgrind.log"
    { callgrind_annotate "$out/callgrind.out" 2>/dev/null | head -40 > "$out/callgrind-top.txt"; } || true
    echo "workload: ftql ${args[*]} (x86-64-v3 build)"
    grep -E "^[0-9,]+ .*PROGRAM TOTALS" "$out/callgrind-top.txt" || true
    echo "wrote $out/callgrind.out and $out/callgrind-top.txt"
    { sed -n '/file:function/,$p' "$out/callgrind-top.txt" | head -10; } || true
    ;;
*)
    echo "usage: scripts/profile.sh [perf|callgrind] [OUT_DIR] [-- FTQL ARGS...]" >&2
    exit 2
    ;;
esac
