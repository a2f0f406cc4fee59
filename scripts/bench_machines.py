#!/usr/bin/env python3
"""Which CPU made each committed speed measurement: every JSON file under results/ that holds the
machine record of `ftql bench --json` (`cpu`, `cpu_family`, `cpu_model`, `cores`, `target_features`), one
row per file, for results/throughput.md to name its machines from the data.

    python3 scripts/bench_machines.py [--root results] > /dev/null   # writes ROOT/machines.csv

AMD's family 23 is Zen and Zen 2 (model 49: EPYC 7002, Zen 2), family 25 Zen 3 and Zen 4
(model 1: EPYC 7003, Zen 3); Intel's are family 6.
"""

import argparse
import csv
import json
import pathlib


def machine(x):
    """The first machine record inside a parsed JSON value, or None."""
    if isinstance(x, dict):
        if "cpu_family" in x and "cpu" in x:
            return x
        x = list(x.values())
    if isinstance(x, list):
        for v in x:
            m = machine(v)
            if m:
                return m
    return None


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--root", default="results")
    a = ap.parse_args()
    root = pathlib.Path(a.root)
    rows = []
    for f in sorted(root.rglob("*.json")):
        try:
            m = machine(json.loads(f.read_text()))
        except (json.JSONDecodeError, UnicodeDecodeError):
            continue
        if m:
            rows.append({"file": f.relative_to(root).as_posix(), "cpu": m["cpu"],
                         "cpu_family": m.get("cpu_family"), "cpu_model": m.get("cpu_model"),
                         "cores": m.get("cores"),
                         "features": " ".join(m.get("target_features", []))})
    out = root / "machines.csv"
    with open(out, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=["file", "cpu", "cpu_family", "cpu_model", "cores", "features"])
        w.writeheader()
        w.writerows(rows)
    print(f"wrote {out}: {len(rows)} files")


if __name__ == "__main__":
    main()
