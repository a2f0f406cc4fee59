#!/usr/bin/env bash
# The printed summaries of scripts/same_results.sh's single runs, compared between two builds
# without the lines issue 47 changed on purpose: the header (the command as given, `  all
# settings:`, or the one `ftql run seed=...` line before it) and the words of the line of
# learners that succeeded (its counts are kept). Any other difference is printed.
#   results/output/printed_check.sh OLD_FTQL NEW_FTQL
set -euo pipefail
old=$1 new=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
sed -n '/^done <<.RUNS.$/,/^RUNS$/p' "$(dirname "$0")/../../scripts/same_results.sh" | sed '1d;$d' > "$work/runs"
i=0 fail=0
while read -r args; do
    i=$((i + 1))
    for b in old new; do
        bin=$old; [ $b = new ] && bin=$new
        # shellcheck disable=SC2086
        "$bin" run $args --out "$work/run$i.csv" 2>&1 | grep -v "s wall\|per second\|steps/s\|^wrote " |
            sed -e 's/, [0-9.]* m*s$//' | grep -v "^ftql run \|^  all settings: " |
            sed -E 's/^  learners (reaching the top|that .+) +([0-9]+ of [0-9]+)/  learners SUCCEEDED \2/' > "$work/$b$i.txt"
    done
    if cmp -s "$work/old$i.txt" "$work/new$i.txt"; then echo "same      run $args"; else echo "DIFFERENT run $args"; diff "$work/old$i.txt" "$work/new$i.txt" || true; fail=1; fi
done < "$work/runs"
exit $fail
