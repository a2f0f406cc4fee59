#!/usr/bin/env python3
"""Two runs of scripts/zen3_limit.py side by side: instructions per lane-step, the port model's
limit and the measured rate, before and after a kernel change.

    python3 scripts/limit_compare.py BEFORE_DIR AFTER_DIR [--title T] > OUT.md

Each directory holds a `limit.csv` as zen3_limit.py writes it. The instruction counts are
callgrind's (deterministic for a given binary and workload); the measured rates are one
`ftql bench` run per directory, at different times, so compare speed with an interleaved run
(scripts/bench_interleaved.sh) instead.
"""

import argparse
import csv
import os


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("before")
    ap.add_argument("after")
    ap.add_argument("--title", default="Instructions per lane-step, before and after")
    a = ap.parse_args()
    load = lambda d: {(r["env"], r["workload"]): r for r in csv.DictReader(open(os.path.join(d, "limit.csv")))}
    b, n = load(a.before), load(a.after)
    print(f"# {a.title}\n")
    print(f"Made by `scripts/limit_compare.py {a.before} {a.after}` from the two `limit.csv` files "
          "(scripts/zen3_limit.py: callgrind's count of each batch workload alone, and the Zen3 port "
          "model). Limits in M lane-steps/s on every core.\n")
    print("| env | workload | instructions before | after | after / before | bound before | bound after | limit before | limit after |")
    print("|---|---|---:|---:|---:|---|---|---:|---:|")
    for key, x in b.items():
        if key not in n:
            continue
        y = n[key]
        ib, ia = float(x["instructions_per_lane_step"]), float(y["instructions_per_lane_step"])
        print(f"| {key[0]} | {key[1]} | {ib:.1f} | {ia:.1f} | {ia / ib:.3f} | {x['bound_by']} | {y['bound_by']} "
              f"| {float(x['limit_per_s']) / 1e6:.0f} | {float(y['limit_per_s']) / 1e6:.0f} |")


if __name__ == "__main__":
    main()
