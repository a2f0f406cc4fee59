#!/usr/bin/env python3
"""Is a build slower than another beyond the noise? From an interleaved benchmark that ran the
base build twice (an A/A pair), per workload and thread column:

- the change: the median over rounds of the same-round ratio NEW / BASE;
- the noise: the same for the base's second copy, AGAIN / BASE, whose true value is 1;
- the band: the range of the noise medians over every workload of the column (the machine's
  spread between two runs of one binary);
- the verdict: a workload is slower beyond the noise when its change is below the band's low
  end, faster beyond it when above the high end, and within the noise otherwise.

    python3 scripts/bench_verdict.py RESULTS.csv BASE NEW AGAIN > VERDICT.md

RESULTS.csv is `scripts/bench_interleaved.sh`'s output (round, env, build, workload, threads_1,
threads_2).
"""

import csv
import statistics
import sys
from collections import defaultdict


def medians(rows, column, num, den):
    """(env, workload) -> median over rounds of num/den in the same round, and the rounds."""
    val = {(r["round"], r["env"], r["workload"], r["build"]): float(r[column]) for r in rows}
    ratios = defaultdict(list)
    for (rnd, env, w, b), x in val.items():
        if b == num and (rnd, env, w, den) in val:
            ratios[(env, w)].append(x / val[(rnd, env, w, den)])
    return {k: (statistics.median(v), len(v)) for k, v in ratios.items()}


def main():
    path, base, new, again = sys.argv[1:5]
    rows = list(csv.DictReader(open(path)))
    rounds = len({r["round"] for r in rows})
    print(f"Made by `scripts/bench_verdict.py {path.split('/')[-1]} {base} {new} {again}` from "
          f"{rounds} interleaved rounds. Each ratio is the median over the rounds of the same-round "
          f"ratio to `{base}`; `{again}` is `{base}` run a second time, so its ratios are the noise. "
          f"The band is the range of the noise ratios over every workload of the column.\n")
    for column in ("threads_1", "threads_2"):
        change = medians(rows, column, new, base)
        noise = medians(rows, column, again, base)
        lo, hi = min(m for m, _ in noise.values()), max(m for m, _ in noise.values())
        verdicts = {}
        for k, (m, _) in change.items():
            verdicts[k] = "slower" if m < lo else "faster" if m > hi else "within the noise"
        count = defaultdict(int)
        for v in verdicts.values():
            count[v] += 1
        threads = column.split("_")[1]
        print(f"## {threads} thread{'s' if threads != '1' else ''}\n")
        print(f"Noise band: {lo:.2f} to {hi:.2f}. Of {len(change)} workloads, "
              f"{count['slower']} slower beyond the noise, {count['faster']} faster beyond it, "
              f"{count['within the noise']} within it.\n")
        print(f"| env | workload | `{new}` / `{base}` | `{again}` / `{base}` (noise) | verdict |")
        print("|---|---|---|---|---|")
        for k in sorted(change, key=lambda k: list(change).index(k)):
            env, w = k
            print(f"| {env} | {w.replace('_', ' ')} | {change[k][0]:.3f} | {noise[k][0]:.3f} | "
                  f"{verdicts[k]} |")
        print()


if __name__ == "__main__":
    main()
