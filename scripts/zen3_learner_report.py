#!/usr/bin/env python3
"""results/zen3/learner.md: the batch learner's diagnosis and speed, every number from the files
beside it (the measurement protocol for this noisy VM: each wall-clock ratio over interleaved rounds with its range,
beside callgrind's instructions per step and llvm-mca's cycles per step).

    python3 scripts/zen3_learner_report.py [--dir results/zen3] > results/zen3/learner.md

Reads DIR/tick/tick.csv (scripts/zen3_tick.py), DIR/learner/interleave.csv, probes.csv and
bench.csv (rounds of `ftql bench`, scripts/bench_interleaved.sh's columns), table3-time.csv and
table3-check.txt, and DIR/limit.csv for the clock.
"""

import argparse
import csv
import os
import statistics
from collections import defaultdict


def read(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def ratios(rows, base, col):
    """{(env, workload, build): (median rate, median same-round ratio, lo, hi)}."""
    val = {(r["round"], r["env"], r["workload"], r["build"]): float(r[col]) for r in rows}
    out = {}
    keys = {(r["env"], r["workload"], r["build"]) for r in rows}
    rounds = sorted({r["round"] for r in rows}, key=int)
    for env, w, b in keys:
        xs = [val[(q, env, w, b)] for q in rounds if (q, env, w, b) in val]
        rs = [val[(q, env, w, b)] / val[(q, env, w, base)] for q in rounds
              if (q, env, w, b) in val and (q, env, w, base) in val]
        out[(env, w, b)] = (statistics.median(xs), statistics.median(rs), min(rs), max(rs), len(rs))
    return out


def fmt_ratio(t):
    return f"{t[1]:.2f} [{t[2]:.2f}–{t[3]:.2f}]"


def range_verdict(lo, hi, more="faster", less="slower"):
    """Every same-round ratio above 1 (the least, `lo`, is): `more`; every one below (the most,
    `hi`): `less`; else no difference detected (the rounds' range holds 1)."""
    if lo > 1:
        return more
    if hi < 1:
        return less
    return "no difference detected"


def verdict(t, more="faster", less="slower"):
    """`range_verdict` of a ratio tuple (median, ..., least, most, ...)."""
    return range_verdict(t[2], t[3], more, less)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--dir", default="results/zen3")
    a = ap.parse_args()
    d = a.dir
    ghz = float(read(os.path.join(d, "limit.csv"))[0]["ghz"])
    tick = read(os.path.join(d, "tick", "tick.csv"))
    L = []
    p = L.append
    p("# The batch learner's tick on AMD Zen 3: diagnosis without counters, and what was tried")
    p("")
    p("Made by `scripts/zen3_learner_report.py` from the files in `tick/` and `learner/`; "
      "README.md says how each was made. `before` is the build of the learner before the "
      "interleaved tick, `after` this one; both x86-64-v3 (AVX2, f64x8 as two ymm registers). "
      f"Cycles from wall clock use the clock of `limit.csv` ({ghz:.2f} GHz).")
    p("")
    p("## The tick, counted (callgrind) and modelled (llvm-mca -mcpu=znver3)")
    p("")
    p("A tick steps one chunk of N lanes once; a pass of the hot loop is K chunks' ticks. "
      "llvm-mca reads the hot loop's instructions in address order without their jumps and "
      "assumes every load hits L1: its cycles count the dependencies, its port bound does not.")
    p("")
    p("| build | env | width | K | instructions / step | loop instructions / tick | llvm-mca cycles / tick | port bound / tick | register-dependency share | mispredicts / tick | stack loads / tick | stack stores / tick |")
    p("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in tick:
        per = float(r["chunk_ticks_per_pass"])
        p(f"| {r['name']} | {r['env']} | {r['width']} | {r['interleave']} | {float(r['instructions_per_step']):.1f} | "
          f"{float(r['loop_instructions_per_tick']):.0f} | {float(r['mca_cycles_per_tick']):.0f} | "
          f"{float(r['mca_block_rthroughput']) / per:.0f} | {100 * float(r['mca_dependency_share']):.0f}% | "
          f"{float(r['mispredicts_per_tick']):.2f} | {float(r['stack_loads_per_tick']):.0f} | "
          f"{float(r['stack_stores_per_tick']):.0f} |")
    p("")
    p("## Memory per learner-step (callgrind's cache simulator: L1 32 KiB, L2 512 KiB, 8-way)")
    p("")
    p("| build | env | width | K | row reads | their L1 misses | their L2 misses | update stores | their L1 misses | other accesses | their L1 misses | their L2 misses |")
    p("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in tick:
        f = lambda k, n=3: f"{float(r[k]):.{n}f}"
        p(f"| {r['name']} | {r['env']} | {r['width']} | {r['interleave']} | {f('row_reads_accesses_per_step', 2)} | "
          f"{f('row_reads_l1_misses_per_step', 4)} | {f('row_reads_l2_misses_per_step', 5)} | "
          f"{f('update_stores_accesses_per_step', 2)} | {f('update_stores_l1_misses_per_step', 5)} | "
          f"{f('other_accesses_per_step', 1)} | {f('other_l1_misses_per_step', 4)} | {f('other_l2_misses_per_step', 5)} |")
    p("")
    probes = os.path.join(d, "learner", "probes.csv")
    if os.path.exists(probes):
        rows = read(probes)
        for col, label in [("threads_1", "1 thread"), ("threads_2", "2 threads")]:
            rt = ratios(rows, "none", col)
            p(f"## Stage-alone: the tick with one stage swapped for a stand-in ({label})")
            p("")
            p("Mountain Car, f64x8, K = 1, `ftql bench --only batch-learner --probe P` (a build with "
              "the `stage-probes` feature), rounds interleaved. A stand-in changes the learning too "
              "(episodes, visited states), so each row is what the tick costs without that stage, "
              "not a result. Cycles per tick from the median rate, per core.")
            p("")
            p("| stand-in | what it removes | M learner-steps/s | / real tick | cycles / tick | rounds | without it, the tick is |")
            p("|---|---|---|---|---|---|---|")
            what = {"none": "nothing (the real tick)", "no-draw": "the random draws (u = 0: always greedy)",
                    "l1-table": "the Q table's size (every lane on lane 0's table, which fits L1)",
                    "fixed-row": "the row read of s' (the carried row reused)",
                    "no-step": "the car step (the cars stand still)",
                    "no-index": "the discretisation (s' = s)"}
            for probe in ["none", "no-draw", "l1-table", "fixed-row", "no-step", "no-index"]:
                t = rt.get(("mountaincar", "batch_learner", probe))
                if not t:
                    continue
                threads = 1 if col == "threads_1" else 2
                cyc = ghz * 1e9 * threads / t[0] * 8
                v = "(the reference)" if probe == "none" else verdict(t)
                p(f"| `{probe}` | {what[probe]} | {t[0] / 1e6:.1f} | {fmt_ratio(t)} | {cyc:.0f} | {t[4]} | {v} |")
            p("")
    inter = os.path.join(d, "learner", "interleave.csv")
    if os.path.exists(inter):
        rows = read(inter)
        p("## K chunks side by side (Mountain Car, f64x8)")
        p("")
        p("`k1`, `k2`, `k4`: this tick with `--learner-interleave K`, against `before`. They ran "
          "with the explorers' second draw computed for every lane and kept by a select; `k1` "
          "was no faster than `before`, so the tick has the branch again.")
        p("")
        p("| threads | build | M learner-steps/s | / before | rounds | verdict |")
        p("|---|---|---|---|---|---|")
        for col in ["threads_1", "threads_2"]:
            rt = ratios(rows, "before", col)
            for b in ["before", "k1", "k2", "k4"]:
                t = rt[("mountaincar", "batch_learner", b)]
                v = "(the reference)" if b == "before" else verdict(t)
                p(f"| {col[-1]} | `{b}` | {t[0] / 1e6:.1f} | {fmt_ratio(t)} | {t[4]} | {v} |")
        p("")
    bench = os.path.join(d, "learner", "bench.csv")
    if os.path.exists(bench):
        rows = read(bench)
        p("## Every workload, before and after (`ftql bench`, interleaved rounds)")
        p("")
        p("| env | workload | before, 1 thread | after / before, 1 thread | before, 2 threads | after / before, 2 threads | rounds | after, 2 threads |")
        p("|---|---|---|---|---|---|---|---|")
        r1, r2 = ratios(rows, "before", "threads_1"), ratios(rows, "before", "threads_2")
        for env in ["mountaincar", "cartpole", "acrobot"]:
            for w in ["scalar_env", "batch_env", "scalar_learner", "batch_learner"]:
                b1, a1 = r1[(env, w, "before")], r1[(env, w, "after")]
                b2, a2 = r2[(env, w, "before")], r2[(env, w, "after")]
                p(f"| {env} | {w.replace('_', ' ')} | {b1[0] / 1e6:.1f} M | {fmt_ratio(a1)} | "
                  f"{b2[0] / 1e6:.1f} M | {fmt_ratio(a2)} | {a2[4]} | {verdict(a2)} |")
        p("")
        p("The batch learners' deterministic companions, from the tick table above "
          "(instructions per step, llvm-mca cycles per step = cycles per tick / 8):")
        p("")
        p("| env | before: instructions / step | after | before: llvm-mca cycles / step | after |")
        p("|---|---|---|---|---|")
        by = {(r["name"], r["env"], r["width"], r["interleave"]): r for r in tick}
        for env in ["mountaincar", "cartpole", "acrobot"]:
            b = by.get(("before", env, "x8", "default"))
            af = by.get(("after", env, "x8", "1"))
            if b and af:
                p(f"| {env} | {float(b['instructions_per_step']):.1f} | {float(af['instructions_per_step']):.1f} | "
                  f"{float(b['mca_cycles_per_step']):.2f} | {float(af['mca_cycles_per_step']):.2f} |")
        p("")
    t3 = os.path.join(d, "learner", "table3-time.csv")
    if os.path.exists(t3):
        rows = read(t3)
        p("## `ftql table3 --seeds 10000`")
        p("")
        p("| run | build | seconds |")
        p("|---|---|---|")
        for r in rows:
            p(f"| {r['run']} | {r['build']} | {float(r['seconds']):.0f} |")
        check = os.path.join(d, "learner", "table3-check.txt")
        if os.path.exists(check):
            last = [l for l in open(check).read().splitlines() if "compared" in l]
            p("")
            p(f"The after build's rows against the committed `results/table3/runs.csv` "
              f"(`scripts/check_table3.py`): {last[-1] if last else 'no comparison line'}.")
        secs = {r["build"]: float(r["seconds"]) for r in rows}
        if "before" in secs and "after" in secs:
            p("")
            p(f"One run each, one after the other: after / before = {secs['after'] / secs['before']:.2f} "
              "(a single pair on a machine that swings by a third: a direction, not a measurement).")
        p("")
    print("\n".join(L))


if __name__ == "__main__":
    main()
