#!/usr/bin/env python3
"""Whether a study run again gives the committed rows, cell for cell.

    python3 scripts/check_rows.py NEW_DIR OLD_DIR

Every row of NEW_DIR/runs.csv (a rerun, often with fewer seeds: `ftql study --seeds 8`) is looked
up in OLD_DIR/runs.csv by (variant, seed) and compared cell by cell, as text, in every column but
the execution ones (`EXECUTION`: the wall clock, and how many learners shared a batch group,
which follows the number of seeds run). Prints every cell that differs, then the counts; exits 1
when a cell differs or a row is missing. scripts/check_table3.py compares Table 3 with the same
`compare`.
"""

import argparse
import csv
import sys

EXECUTION = {"wall_ns_to_first_success", "group_lanes"}


def rows(path):
    """A runs.csv's rows by (variant, seed)."""
    with open(path) as f:
        return {(r["variant"], r["seed"]): r for r in csv.DictReader(f)}


def compare(committed, fresh, name, against):
    """Prints every cell of `fresh` that differs from the committed row, then the counts
    (`against` names the committed file); 1 on any difference or missing row."""
    bad, cells, missing = 0, 0, 0
    for key, r in fresh.items():
        c = committed.get(key)
        if c is None:
            missing += 1
            print(f"{key}: no such row in {against}")
            continue
        for col, v in r.items():
            if col in EXECUTION:
                continue
            cells += 1
            if c[col] != v:
                bad += 1
                print(f"{key} {col}: committed {c[col]!r}, now {v!r}")
    print(f"{name}: {len(fresh)} rows, {cells} cells compared with {against}: {bad} differ"
          + (f", {missing} rows missing" if missing else ""))
    return 1 if bad or missing else 0


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("new")
    ap.add_argument("old")
    a = ap.parse_args()
    sys.exit(compare(rows(f"{a.old}/runs.csv"), rows(f"{a.new}/runs.csv"), a.new,
                     f"{a.old}/runs.csv"))


if __name__ == "__main__":
    main()
