#!/usr/bin/env python3
"""Does the current binary reproduce the committed Table 3 bit for bit?

Runs `ftql table3 --seeds N --out DIR` and compares its runs.csv with results/table3/runs.csv,
row by row for the seeds both hold (variant, seed), in every column but the execution ones
(the wall clock and the learners that shared it). Prints the count of rows and cells compared and
every mismatch; exits 1 on any.

Usage: python3 scripts/check_table3.py [--seeds 10000] [--ftql target/release/ftql] [--out DIR]
"""

import argparse
import csv
import subprocess
import sys
import tempfile
from pathlib import Path

EXECUTION = {"wall_ns_to_first_success", "group_lanes"}


def rows(path):
    with open(path) as f:
        return {(r["variant"], r["seed"]): r for r in csv.DictReader(f)}


def main():
    root = Path(__file__).resolve().parent.parent
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", type=int, default=10000)
    ap.add_argument("--ftql", default=str(root / "target/release/ftql"))
    ap.add_argument("--out", default=None)
    a = ap.parse_args()
    if not 1 <= a.seeds <= 10000:
        ap.error("--seeds must be in 1..=10000 (the committed study's seeds)")
    out = Path(a.out or tempfile.mkdtemp(prefix="ftql-table3-"))
    subprocess.run([a.ftql, "table3", "--seeds", str(a.seeds), "--out", str(out)], check=True,
                   stdout=subprocess.DEVNULL)
    committed = rows(root / "results/table3/runs.csv")
    fresh = rows(out / "runs.csv")
    bad, cells = 0, 0
    for key, r in fresh.items():
        c = committed[key]
        for col, v in r.items():
            if col in EXECUTION:
                continue
            cells += 1
            if c[col] != v:
                bad += 1
                print(f"{key} {col}: committed {c[col]!r}, now {v!r}")
    print(f"{len(fresh)} rows, {cells} cells compared with results/table3/runs.csv: "
          f"{bad} differ")
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
