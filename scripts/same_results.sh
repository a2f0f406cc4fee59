#!/usr/bin/env bash
# Bit-for-bit check of a code change: run every study file in studies/ (few seeds) and a set of
# single runs of every learner on every environment with two builds of ftql, and compare what
# they write, execution columns (wall clock, lane grouping) aside.
#
#   scripts/same_results.sh OLD_FTQL NEW_FTQL [SEEDS]
#
# OLD_FTQL is typically a build of the previous commit (git worktree add /tmp/old HEAD~1 &&
# cargo build --release there). Prints one line per comparison and exits 1 on any difference.
set -euo pipefail
old=$1 new=$2 seeds=${3:-3}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail=0
# runs.csv without the execution columns (wall_ns_*, group_lanes, seconds).
strip() {
    python3 - "$1" <<'PY'
import csv, sys
rows = list(csv.reader(open(sys.argv[1])))
keep = [i for i, h in enumerate(rows[0]) if not (h.startswith("wall_") or h in ("group_lanes", "seconds", "threads"))]
for r in rows:
    print(",".join(r[i] for i in keep))
PY
}
# The learner configurations of a study's manifest (its execution fields aside).
cfgs() {
    python3 -c 'import json,sys; m=json.load(open(sys.argv[1])); print(json.dumps(m["body"]["study"], sort_keys=True))' "$1"
}
compare() { # name file_old file_new
    if cmp -s "$2" "$3"; then echo "same      $1"; else echo "DIFFERENT $1"; diff "$2" "$3" | head -5 || true; fail=1; fi
}
# ONLY_RUNS=1 skips the study files.
for study in studies/*.toml; do
    [ "${ONLY_RUNS:-}" = 1 ] && break
    name=$(basename "$study" .toml)
    if grep -qE '^\s*algo\s*=\s*"(dqn|double-dqn|dueling-dqn|rainbow|ft-dqn|ft-rainbow)"' "$study"; then
        continue # deep studies: the single runs below cover their learners
    fi
    for b in old new; do
        bin=$old; [ $b = new ] && bin=$new
        if ! "$bin" study --config "$study" --seeds "$seeds" --out "$work/$b-$name" > "$work/$b-$name.log" 2>&1; then
            echo "FAILED    $b study $name: $(tail -1 "$work/$b-$name.log")"; fail=1; continue 2
        fi
        strip "$work/$b-$name/runs.csv" > "$work/$b-$name.csv"
        cfgs "$work/$b-$name/study.json" > "$work/$b-$name.json"
    done
    compare "study $name runs" "$work/old-$name.csv" "$work/new-$name.csv"
    compare "study $name manifest" "$work/old-$name.json" "$work/new-$name.json"
done
i=0
while read -r args; do
    [ -z "$args" ] && continue
    i=$((i + 1))
    for b in old new; do
        bin=$old; [ $b = new ] && bin=$new
        # shellcheck disable=SC2086
        if ! "$bin" run $args --out "$work/$b-run$i.csv" > "$work/$b-run$i.txt" 2>&1; then
            echo "FAILED    $b run $args: $(tail -1 "$work/$b-run$i.txt")"; fail=1; continue 2
        fi
        strip "$work/$b-run$i.csv" > "$work/$b-run$i.stripped"
        grep -v "s wall\|per second\|steps/s" "$work/$b-run$i.txt" | sed -e "s#$work/$b-#OUT/#g" -e 's/, [0-9.]* m*s$//' > "$work/$b-run$i.log" || true
    done
    compare "run $args" "$work/old-run$i.stripped" "$work/new-run$i.stripped"
    compare "run $args (printed)" "$work/old-run$i.log" "$work/new-run$i.log"
done <<'RUNS'
--env mountaincar --algo ftql --episodes 300 --seeds 4 --engine batch
--env mountaincar --algo ql --episodes 200 --action-noise 0.1 --velocity-noise 0.001 --obs-noise-position 0.01 --shift-at 100 --shift force=0.0008,gravity=0.003 --robustness
--env cartpole --algo ftql --episodes 200 --seeds 4 --masscart 1.5 --force-mag 8 --start-low -0.1 --start-high 0.1
--env cartpole --algo ql --episodes 150 --shift-at 50 --shift masspole=0.2,max_steps=300 --robustness --obs-noise 0.01,0,0,0
--env acrobot --algo ftql --episodes 60 --seeds 3 --link-mass-2 1.2 --torque-noise-max 0.1 --engine batch
--env acrobot --algo ql --episodes 40 --shift-at 20 --shift link_moi=1.5,action_noise=0.1 --robustness
--env mountaincar --algo dqn --total-steps 3000 --learning-starts 500 --net 16,16
--env mountaincar --algo rainbow --total-steps 2000 --learning-starts 500 --net 16 --goal-reward 0.5
--env cartpole --algo ft-dqn --total-steps 3000 --learning-starts 500 --net 16,16
--env cartpole --algo ft-rainbow --total-steps 2000 --learning-starts 500 --net 16
--env acrobot --algo dueling-dqn --total-steps 2000 --learning-starts 500 --net 16,16 --robustness
--env acrobot --algo double-dqn --total-steps 2000 --learning-starts 500 --net 16,16 --obs-scale unit
RUNS
exit $fail
