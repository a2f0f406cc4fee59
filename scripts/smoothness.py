#!/usr/bin/env python3
"""How smooth is each learner's curve once it has reached the top? (results/figure4/)

    python3 scripts/smoothness.py results/figure4 > results/figure4/smoothness.md

Reads a study folder's manifest (study.json) and chunks (chunks/*.json: every run's window mean
returns, which chunks held up to format 2; format 3 keeps histograms over the runs instead, and the
script says so and stops). For each run, the windows after its first successful window (mean return > -200) are
its "after first success" part. Two measures per run, then the median and quartiles over the runs
that succeeded:

  * spread: the standard deviation of those window returns (how far the curve wanders);
  * jitter: the mean absolute change from one window to the next (how jagged it is).

Lower is smoother. Standard library only.
"""
import json
import pathlib
import statistics
import sys


def quartiles(xs):
    xs = sorted(xs)
    if not xs:
        return None
    if len(xs) == 1:
        return xs[0], xs[0], xs[0]
    q = statistics.quantiles(xs, n=4, method="inclusive")
    return q[0], statistics.median(xs), q[2]


def main():
    d = pathlib.Path(sys.argv[1])
    study = json.loads((d / "study.json").read_text())["body"]["study"]
    names = [v["name"] for v in study["variants"]]
    curves = {i: [] for i in range(len(names))}
    for f in sorted((d / "chunks").glob("*.json")):
        body = json.loads(f.read_text())["body"]
        if not isinstance(body["curves"], list):
            # Format 3 (issue 23) keeps the curves as mergeable histograms, not run by run.
            print(f"error: {f} holds curve summaries, not each run's curve: this script needs "
                  "chunks of format 2 (ftql before commit 6a8e047), which kept every run's windows",
                  file=sys.stderr)
            sys.exit(2)
        curves[body["variant"]].extend(body["curves"])
    print("| variant | runs | runs that succeeded | windows after first success (median) "
          "| spread: SD of window returns, median (IQR) | jitter: mean abs change between windows, median (IQR) |")
    print("|---|---|---|---|---|---|")
    for i, name in enumerate(names):
        spreads, jitters, lengths = [], [], []
        for c in curves[i]:
            first = next((k for k, m in enumerate(c) if m > -200.0), None)
            if first is None:
                continue
            after = c[first:]
            lengths.append(len(after))
            spreads.append(statistics.pstdev(after) if len(after) > 1 else 0.0)
            jitters.append(statistics.fmean(abs(b - a) for a, b in zip(after, after[1:])) if len(after) > 1 else 0.0)
        fmt = lambda q: "–" if q is None else f"{q[1]:.1f} ({q[0]:.1f}–{q[2]:.1f})"
        med_len = f"{statistics.median(lengths):.0f}" if lengths else "–"
        print(f"| {name} | {len(curves[i])} | {len(spreads)} | {med_len} | {fmt(quartiles(spreads))} | {fmt(quartiles(jitters))} |")


if __name__ == "__main__":
    main()
