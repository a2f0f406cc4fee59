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


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    ours, sb3 = (list(csv.DictReader(open(p))) for p in sys.argv[1:])
    metrics = [
        ("first_success_episode", "first success, training episode", False),
        ("eval_mean_return", "greedy eval mean return", False),
        ("eval_success_rate", "greedy eval success rate", True),
    ]
    print(f"| median (range) | ftql ({len(ours)} seeds) | SB3 ({len(sb3)} seeds) |")
    print("|---|---|---|")
    for k, label, pct in metrics:
        print(f"| {label} | {describe(column(ours, k), pct)} | {describe(column(sb3, k), pct)} |")
    print()
    f_first, s_first = (statistics.median(column(x, "first_success_episode")) for x in (ours, sb3))
    rel = abs(f_first - s_first) / s_first if s_first not in (0, INF) else INF
    print(f"- first success within 30% of SB3's: {fmt(f_first)} against {fmt(s_first)}, "
          f"{100 * rel:.1f}% apart: {'holds' if rel <= 0.30 else 'does not hold'}")
    for k, label, pct in metrics[1:]:
        f_med = statistics.median(column(ours, k))
        s = column(sb3, k)
        s_med, spread = statistics.median(s), statistics.stdev(s) if len(s) > 1 else 0.0
        bar = s_med - spread
        print(f"- {label} at least SB3's median minus its spread: {fmt(f_med, pct)} against "
              f"{fmt(s_med, pct)} - {fmt(spread, pct)} = {fmt(bar, pct)}: "
              f"{'holds' if f_med >= bar else 'does not hold'}")


if __name__ == "__main__":
    main()
