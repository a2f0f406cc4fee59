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
import subprocess
import sys
import tempfile
from pathlib import Path

from check_rows import compare, rows

TABLE3 = "results/table3/runs.csv"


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
    committed = rows(root / TABLE3)
    if a.runs:
        for d in a.runs:
            if not (Path(d) / "runs.csv").is_file():
                ap.error(f"--runs {d}: no runs.csv there")
        sys.exit(max(compare(committed, rows(Path(d) / "runs.csv"), d, TABLE3) for d in a.runs))
    out = Path(a.out or tempfile.mkdtemp(prefix="ftql-table3-"))
    subprocess.run([a.ftql, "table3", "--seeds", str(a.seeds), "--out", str(out)], check=True,
                   stdout=subprocess.DEVNULL)
    sys.exit(compare(committed, rows(out / "runs.csv"), str(out), TABLE3))


if __name__ == "__main__":
    main()
