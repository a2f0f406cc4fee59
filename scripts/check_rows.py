#!/usr/bin/env python3
"""Whether a study run again gives the committed rows, cell for cell.

    python3 scripts/check_rows.py NEW_DIR OLD_DIR [--ignore COL ...]

Every row of NEW_DIR/runs.csv (a rerun, often with fewer seeds: `ftql study --seeds 8`) is looked
up in OLD_DIR/runs.csv by (variant, seed) and compared cell by cell, as text. The wall clock
(`wall_*`) and `group_lanes` (how many learners shared a batch group, which follows the number of
seeds run) are left out by default. Prints one line; exits 1 when a cell differs or a row is
missing.
"""

import argparse
import csv
import sys


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("new")
    ap.add_argument("old")
    ap.add_argument("--ignore", nargs="*", default=["group_lanes"])
    a = ap.parse_args()
    old = {(r["variant"], r["seed"]): r for r in csv.DictReader(open(f"{a.old}/runs.csv"))}
    new = list(csv.DictReader(open(f"{a.new}/runs.csv")))
    cells = differ = missing = 0
    for r in new:
        o = old.get((r["variant"], r["seed"]))
        if o is None:
            missing += 1
            continue
        for k, v in r.items():
            if k.startswith("wall_") or k in a.ignore:
                continue
            cells += 1
            if o.get(k) != v:
                differ += 1
                if differ <= 5:
                    print(f"  {r['variant']} seed {r['seed']} {k}: {o.get(k)} -> {v}", file=sys.stderr)
    print(f"{a.new}: {len(new)} rows, {cells} cells against {a.old}/runs.csv: {differ} differ, "
          f"{missing} rows missing")
    sys.exit(1 if differ or missing else 0)


if __name__ == "__main__":
    main()
