#!/usr/bin/env python3
"""Issue 32's targets against what was measured on this machine, from the committed files in
results/zen3/ (so every figure in the table comes from data):

    python3 scripts/zen3_targets.py [--dir results/zen3] > results/zen3/targets.md

Reads `bench-mountaincar.json` and `bench-cartpole.json` (ftql bench, 2 threads, as zen3_limit.py
ran them), `limit.csv`, `table3-time.csv`, `classic-cartpole.json`
(scripts/bench_classic_envs.py --only cartpole --envs 65536), `python-bench.json`
(python/benchmarks/bench_step.py) and `zoo-speed.json` (scripts/zoo_speed.py). Also writes
`targets.csv` beside them for pandas.
"""

import argparse
import csv
import json
import os
import statistics


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--dir", default="results/zen3")
    a = ap.parse_args()
    d = a.dir
    load = lambda f: json.load(open(os.path.join(d, f)))
    mc = load("bench-mountaincar.json")
    rows = []

    def target(name, measured, goal, unit, met, source):
        rows.append({"target": name, "measured": measured, "goal": goal, "unit": unit,
                     "met": "yes" if met else "no", "source": source})

    g = 1e9
    target("Mountain Car batch env, 2 cores", mc["batch_env"]["threads_all"] / g, 1.0, "G car-steps/s",
           mc["batch_env"]["threads_all"] >= 1e9, "bench-mountaincar.json")
    target("Mountain Car batch learner, 2 cores", mc["batch_learner"]["threads_all"] / g, 0.3,
           "G learner-steps/s", mc["batch_learner"]["threads_all"] >= 0.3e9, "bench-mountaincar.json")
    r = mc["ratios"]["learner_batch_over_scalar"]
    target("batch learner / scalar learner, 1 core", r, 4.0, "×", r >= 4.0, "bench-mountaincar.json")
    t3 = [r for r in csv.DictReader(open(os.path.join(d, "table3-time.csv"))) if r["build"] == "after"]
    secs = statistics.median(float(r["seconds"]) for r in t3)
    target("`ftql table3 --seeds 10000`", secs, 80, "s", secs <= 80, "table3-time.csv")
    cp = load("classic-cartpole.json")["median"]["cartpole"]
    gym_key = next(k for k in cp if k.startswith("gymnasium"))
    ratio = cp["ftql batch_env all cores"] / cp[gym_key]
    target("CartPole batch env / Gymnasium CartPoleVectorEnv (N = 65536), 2 cores", ratio, 30, "×",
           ratio >= 30, "classic-cartpole.json")
    lim = list(csv.DictReader(open(os.path.join(d, "limit.csv"))))
    low = min(lim, key=lambda r: float(r["measured_over_limit"]))
    share = float(low["measured_over_limit"])
    target(f"every batch workload at 60% of its limit (lowest: {low['env']} {low['workload']})",
           100 * share, 60, "%", share >= 0.6, "limit.csv")
    py = load("python-bench.json")
    fast = next(r["ftql_fast"] for r in py["rows"] if r["n"] == 65536)
    target("Python fast vector env, N = 65536", fast / 1e6, 200, "M steps/s", fast >= 200e6,
           "python-bench.json")
    zoo = load("zoo-speed.json")
    target("zoo DQN env steps/s, 1 core, / SB3's", zoo["ratio_median"], 3.5, "×",
           zoo["ratio_median"] >= 3.5, "zoo-speed.json")
    with open(os.path.join(d, "targets.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    print("# Issue 32's targets on this machine\n")
    print(f"Made by `scripts/zen3_targets.py --dir {d}` from the files named in the last column "
          "(every one in this folder). Medians of the runs each file holds.\n")
    print("| target | measured | goal | unit | met | from |")
    print("|---|---:|---:|---|---|---|")
    for r in rows:
        m = r["measured"]
        print(f"| {r['target']} | {m:.3g} | {r['goal']:g} | {r['unit']} | {r['met']} | `{r['source']}` |")


if __name__ == "__main__":
    main()
