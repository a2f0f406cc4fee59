#!/usr/bin/env python3
"""Summarise an interleaved benchmark: medians per build, and each build's ratio to a base build
within the same round (the machine drifts, so only same-round ratios compare).

    python3 scripts/interleaved.py RESULTS.csv BASE [--column rate] [--title T] > RESULTS.md

RESULTS.csv has the columns round, env, build, workload and one or more rate columns (car-steps
or learner-steps per second), as `scripts/bench_interleaved.sh` writes them.
"""

import argparse
import csv
import statistics
from collections import defaultdict


def table(path, base, column="rate"):
    """The summary of RESULTS.csv at `path` against `base`, as Markdown (without the title)."""
    rows = list(csv.DictReader(open(path)))
    builds = list(dict.fromkeys(r["build"] for r in rows))
    keys = list(dict.fromkeys((r["env"], r["workload"]) for r in rows))
    val = {(r["round"], r["env"], r["workload"], r["build"]): float(r[column]) for r in rows}
    rounds = sorted({r["round"] for r in rows}, key=int)
    others = [b for b in builds if b != base]
    out = [f"Made by `scripts/interleaved.py {str(path).split('/')[-1]} {base} --column {column}` from "
           f"{len(rounds)} interleaved rounds. Medians in M steps/s; each ratio is the median over the rounds "
           f"of the same-round ratio to `{base}`, with its range.\n"]
    out.append("| env | workload | " + " | ".join(f"`{b}`" for b in builds) + " | "
               + " | ".join(f"`{b}` / `{base}`" for b in others) + " |")
    out.append("|---|---|" + "---|" * (len(builds) + len(others)))
    for env, w in keys:
        med = []
        for b in builds:
            xs = [val[(r, env, w, b)] for r in rounds if (r, env, w, b) in val]
            med.append(f"{statistics.median(xs) / 1e6:.1f}" if xs else "–")
        rat = []
        for b in others:
            rs = [val[(r, env, w, b)] / val[(r, env, w, base)] for r in rounds
                  if (r, env, w, b) in val and (r, env, w, base) in val]
            rat.append(f"{statistics.median(rs):.2f} [{min(rs):.2f}–{max(rs):.2f}]" if rs else "–")
        out.append(f"| {env} | {w.replace('_', ' ')} | " + " | ".join(med) + " | " + " | ".join(rat) + " |")
    return "\n".join(out)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("csv")
    ap.add_argument("base")
    ap.add_argument("--column", default="rate")
    ap.add_argument("--title", default="Interleaved benchmark")
    a = ap.parse_args()
    print(f"# {a.title}\n")
    print(table(a.csv, a.base, a.column))


if __name__ == "__main__":
    main()
