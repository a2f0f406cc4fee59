#!/usr/bin/env python3
"""Does the current binary reproduce the committed Table 3 bit for bit?

Runs `ftql table3 --seeds N --out DIR` and compares its runs.csv with results/table3/runs.csv,
row by row for the seeds both hold (variant, seed), in every column but the execution ones
(the wall clock and the learners that shared it). Prints the count of rows and cells compared and
every mismatch; exits 1 on any.

Usage: python3 scripts/check_table3.py [--seeds 10000] [--ftql target/release/ftql] [--out DIR]
       python3 scripts/check_table3.py --runs DIR [DIR ...]   # compare runs already made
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
    ap.add_argument("--runs", nargs="+", metavar="DIR", help="compare these `ftql table3 --out` folders instead of running")
    a = ap.parse_args()
    if not 1 <= a.seeds <= 10000:
        ap.error("--seeds must be in 1..=10000 (the committed study's seeds)")
    committed = rows(root / "results/table3/runs.csv")
    if a.runs:
        for d in a.runs:
            if not (Path(d) / "runs.csv").is_file():
                ap.error(f"--runs {d}: no runs.csv there")
        sys.exit(max(compare(committed, rows(Path(d) / "runs.csv"), d) for d in a.runs))
    out = Path(a.out or tempfile.mkdtemp(prefix="ftql-table3-"))
    subprocess.run([a.ftql, "table3", "--seeds", str(a.seeds), "--out", str(out)], check=True,
                   stdout=subprocess.DEVNULL)
    sys.exit(compare(committed, rows(out / "runs.csv"), str(out)))


def compare(committed, fresh, name):
    """Prints every cell of `fresh` that differs from the committed row, then the counts; 1 on
    any difference."""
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
    print(f"{name}: {len(fresh)} rows, {cells} cells compared with results/table3/runs.csv: "
          f"{bad} differ")
    return 1 if bad else 0


if __name__ == "__main__":
    main()
