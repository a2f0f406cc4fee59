#!/usr/bin/env python3
"""The Python vector env of two builds, interleaved: python/benchmarks/bench_step.py run by the
Python of each build's venv in turn, `--rounds` times, and the ratio after/before of every figure
within each round (a noisy machine moves both sides of a round alike).

Usage:

    python3 scripts/python_interleaved.py --before VENV_PY --after VENV_PY [--rounds 5]
        [--sizes 64,1024,65536] [--reps 3] [--csv out.csv] [--md out.md]
    python3 scripts/python_interleaved.py --from-csv out.csv --md out.md   # the table again

Each venv has its build of the ftql wheel installed. The CSV has one row per round, build, size
and column (steps/s); the Markdown table gives, per size and column, the median rate of each build
and the median, least and most of the per-round ratios.
"""

import argparse
import csv
import datetime
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile

COLUMNS = ["ftql_fast", "ftql_fast_nocopy", "ftql_exact"]
BENCH = os.path.join(os.path.dirname(__file__), "..", "python", "benchmarks", "bench_step.py")


def run(python, sizes, reps):
    with tempfile.TemporaryDirectory() as d:
        out = os.path.join(d, "b.json")
        subprocess.run([python, BENCH, "--reps", str(reps), "--sizes", sizes, "--json", out],
                       check=True, capture_output=True)
        return json.load(open(out))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--before", help="the Python of the venv with the build before")
    ap.add_argument("--after", help="the Python of the venv with the build after")
    ap.add_argument("--from-csv", help="render the table of a CSV this script wrote, no run")
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--sizes", default="64,1024,65536")
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--csv")
    ap.add_argument("--md")
    a = ap.parse_args()
    if a.rounds < 1 or a.reps < 1:
        sys.exit("--rounds and --reps must be at least 1")
    if a.from_csv:
        rows = [dict(x, round=int(x["round"]), n=int(x["n"]), steps_per_sec=float(x["steps_per_sec"]))
                for x in csv.DictReader(open(a.from_csv))]
        a.rounds = max(x["round"] for x in rows)
    elif not (a.before and a.after):
        sys.exit("give --before and --after (or --from-csv)")
    else:
        rows = measure(a)
    if a.csv and not a.from_csv:
        with open(a.csv, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)
    table = render(rows, a.rounds)
    print(table)
    if a.md:
        src = a.from_csv or a.csv or "this run"
        head = (f"`scripts/python_interleaved.py`, {a.rounds} interleaved rounds of "
                f"`python/benchmarks/bench_step.py` per build (`{os.path.basename(src)}`), on "
                f"{cpu()} ({os.cpu_count()} cores), table made {datetime.date.today()}. "
                "Rates are the medians of the rounds; ratios are taken within each round.\n\n")
        open(a.md, "w").write(head + table)


def cpu():
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def measure(a):
    rows = []
    for r in range(1, a.rounds + 1):
        for build, py in [("before", a.before), ("after", a.after)]:
            res = run(py, a.sizes, a.reps)
            for row in res["rows"]:
                for c in COLUMNS:
                    rows.append({"round": r, "build": build, "n": row["n"], "column": c, "steps_per_sec": row[c]})
            print(f"round {r}/{a.rounds}: {build} done", file=sys.stderr)
    return rows


def render(rows, rounds):
    rate = {(x["round"], x["build"], x["n"], x["column"]): x["steps_per_sec"] for x in rows}
    sizes = sorted({x["n"] for x in rows})
    lines = ["| N | column | before (median, M/s) | after (median, M/s) | after / before: median | least | most |",
             "|---|---|---|---|---|---|---|"]
    for n in sizes:
        for c in COLUMNS:
            rs = range(1, rounds + 1)
            ratios = [rate[(r, "after", n, c)] / rate[(r, "before", n, c)] for r in rs]
            med = {b: statistics.median(rate[(r, b, n, c)] for r in rs) / 1e6 for b in ("before", "after")}
            lines.append(f"| {n} | {c} | {med['before']:.1f} | {med['after']:.1f} | "
                         f"{statistics.median(ratios):.2f} | {min(ratios):.2f} | {max(ratios):.2f} |")
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    main()
