#!/usr/bin/env python3
"""ftql's zoo DQN beside Stable-Baselines3's on one environment (issue 20), from the two per-seed
CSV files: `ftql run --env E --algo dqn --preset zoo --seeds 10 --out ftql-seeds.csv` and
`scripts/sb3_zoo_dqn.py --env E --seeds 10 --out sb3-seeds.csv`.

    python3 scripts/compare_sb3.py results/cartpole/dqn/ftql-seeds.csv results/cartpole/dqn/sb3-seeds.csv

Prints a Markdown table (median and range over seeds of the first successful training episode,
the greedy evaluation's mean return and success rate) and the issue's three checks:
- ftql's median first successful episode within 30% of SB3's;
- ftql's median greedy success rate at least SB3's median minus SB3's run-to-run spread;
- ftql's median greedy return at least SB3's median minus SB3's spread.
The spread is the sample standard deviation over SB3's seeds. A run that never succeeds in
training counts as later than any that does. Standard library only.
"""
import csv
import statistics
import sys

INF = float("inf")


def column(rows, k):
    return [INF if r[k] == "" else float(r[k]) for r in rows]


def fmt(x, pct=False):
    if x == INF:
        return "never"
    return f"{100 * x:.0f}%" if pct else (f"{x:.0f}" if x == int(x) else f"{x:.2f}")


def describe(xs, pct=False):
    return f"{fmt(statistics.median(xs), pct)} ({fmt(min(xs), pct)} to {fmt(max(xs), pct)})"


# The bar on first success, fixed before the runs.
WITHIN = 0.30
METRICS = [
    ("first_success_episode", "first success, training episode", False),
    ("eval_mean_return", "greedy eval mean return", False),
    ("eval_success_rate", "greedy eval success rate", True),
]


def checks(ours, sb3):
    """The three checks, from the two csv files' rows: (column, ftql's median, SB3's median, the
    bar's term, holds). For first success the term is the relative gap (at most WITHIN); for the
    greedy columns it is SB3's spread (ftql's median at least SB3's median minus it)."""
    out = []
    for k, _, _ in METRICS:
        f, s = column(ours, k), column(sb3, k)
        f_med, s_med = statistics.median(f), statistics.median(s)
        if k == "first_success_episode":
            rel = abs(f_med - s_med) / s_med if s_med not in (0, INF) else INF
            out.append((k, f_med, s_med, rel, rel <= WITHIN))
        else:
            spread = statistics.stdev(s) if len(s) > 1 else 0.0
            out.append((k, f_med, s_med, spread, f_med >= s_med - spread))
    return out


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    ours, sb3 = (list(csv.DictReader(open(p))) for p in sys.argv[1:])
    print(f"| median (range) | ftql ({len(ours)} seeds) | SB3 ({len(sb3)} seeds) |")
    print("|---|---|---|")
    for k, label, pct in METRICS:
        print(f"| {label} | {describe(column(ours, k), pct)} | {describe(column(sb3, k), pct)} |")
    print()
    labels = {k: (label, pct) for k, label, pct in METRICS}
    for k, f_med, s_med, term, holds in checks(ours, sb3):
        label, pct = labels[k]
        verdict = "holds" if holds else "does not hold"
        if k == "first_success_episode":
            print(f"- first success within {100 * WITHIN:.0f}% of SB3's: {fmt(f_med)} against {fmt(s_med)}, "
                  f"{100 * term:.1f}% apart: {verdict}")
        else:
            print(f"- {label} at least SB3's median minus its spread: {fmt(f_med, pct)} against "
                  f"{fmt(s_med, pct)} - {fmt(term, pct)} = {fmt(s_med - term, pct)}: {verdict}")


if __name__ == "__main__":
    main()
