#!/usr/bin/env python3
"""Peak memory and file size of a Table 3 study against its seed count (issue 23).

For each seed count S it runs, each under `/usr/bin/time -f %M` (peak resident set, KB):
  ftql table3 --seeds S --out DIR/whole-S                    (one machine)
  ftql table3 --seeds S --shard I/2 --out DIR/shard-S-I     (I = 0, 1: two shards)
  ftql merge DIR/shard-S-0 DIR/shard-S-1 --out DIR/merged-S (the step that brings them together)
and reports the peaks, the size of the chunk files, and the growth per run between the smallest
and the largest S (4 learners a seed, so 4 * S runs). Standard library only.

  python3 scripts/memory_growth.py --seeds 2000 8000 --out /tmp/memory-growth
"""
import argparse
import os
import shutil
import subprocess
import sys
import time


def peak_kb(cmd):
    """Run cmd under /usr/bin/time; its peak RSS in KB and its wall time."""
    t0 = time.monotonic()
    p = subprocess.run(["/usr/bin/time", "-f", "%M"] + cmd, stdout=subprocess.DEVNULL,
                       stderr=subprocess.PIPE, text=True)
    wall = time.monotonic() - t0
    if p.returncode != 0:
        sys.exit(f"failed ({p.returncode}): {' '.join(cmd)}\n{p.stderr}")
    return int(p.stderr.strip().splitlines()[-1]), wall


def size_of(path):
    total = 0
    for root, _, files in os.walk(path):
        total += sum(os.path.getsize(os.path.join(root, f)) for f in files)
    return total


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--ftql", default="target/release/ftql")
    ap.add_argument("--seeds", type=int, nargs="+", default=[2000, 8000])
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--out", default="/tmp/ftql-memory-growth")
    a = ap.parse_args()
    if len(a.seeds) < 2 or any(s < 2 for s in a.seeds):
        sys.exit("--seeds: give at least two seed counts, each at least 2")
    shutil.rmtree(a.out, ignore_errors=True)
    os.makedirs(a.out)
    rows = []
    for s in sorted(a.seeds):
        base = [a.ftql, "table3", "--seeds", str(s), "--threads", str(a.threads)]
        whole = os.path.join(a.out, f"whole-{s}")
        kb, wall = peak_kb(base + ["--out", whole])
        shards = [os.path.join(a.out, f"shard-{s}-{i}") for i in range(2)]
        for i, d in enumerate(shards):
            peak_kb(base + ["--shard", f"{i}/2", "--out", d])
        merged = os.path.join(a.out, f"merged-{s}")
        mkb, mwall = peak_kb([a.ftql, "merge"] + shards + ["--out", merged])
        rows.append(dict(seeds=s, runs=4 * s, table3_kb=kb, table3_s=wall, merge_kb=mkb,
                         merge_s=mwall, chunks_bytes=size_of(os.path.join(whole, "chunks")),
                         runs_csv_bytes=os.path.getsize(os.path.join(whole, "runs.csv"))))
        print(f"seeds {s}: table3 {kb / 1024:.1f} MB ({wall:.0f} s), merge {mkb / 1024:.1f} MB, "
              f"chunks {rows[-1]['chunks_bytes'] / 1e6:.2f} MB", file=sys.stderr)
    lo, hi = rows[0], rows[-1]
    d = hi["runs"] - lo["runs"]
    print("| seeds | runs | `ftql table3` peak | `ftql merge` peak (2 shards) | chunk files | runs.csv |")
    print("|---:|---:|---:|---:|---:|---:|")
    for r in rows:
        print(f"| {r['seeds']:,} | {r['runs']:,} | {r['table3_kb'] / 1024:.1f} MB | "
              f"{r['merge_kb'] / 1024:.1f} MB | {r['chunks_bytes'] / 1e6:.2f} MB | "
              f"{r['runs_csv_bytes'] / 1e6:.2f} MB |")
    per = lambda k: (hi[k] - lo[k]) * (1024 if k.endswith("_kb") else 1) / d
    print()
    print(f"Growth per run from {lo['seeds']:,} to {hi['seeds']:,} seeds: `ftql table3` "
          f"{per('table3_kb'):.0f} bytes, `ftql merge` {per('merge_kb'):.0f} bytes, chunk files "
          f"{per('chunks_bytes'):.0f} bytes, runs.csv {per('runs_csv_bytes'):.0f} bytes.")


if __name__ == "__main__":
    main()
