#!/usr/bin/env python3
"""Issue 32's targets against what was measured on this machine, from the committed files in
results/zen3/ (so every figure in the table comes from data):

    python3 scripts/zen3_targets.py [--dir results/zen3] > results/zen3/targets.md

Reads `bench-mountaincar.json` and `bench-cartpole.json` (ftql bench, 2 threads, as zen3_limit.py
ran them), `limit.csv`, `table3-time.csv`, `classic-cartpole.json`
(scripts/bench_classic_envs.py --only cartpole --envs 65536), `python-bench.json`
(python/benchmarks/bench_step.py) and `zoo-speed.json` (scripts/zoo_speed.py). Also writes
`targets.csv` beside them for pandas.

    python3 scripts/zen3_targets.py --protocol --dir results/zen3/protocol > results/zen3/protocol/targets.md

With `--protocol`, the goals set for the batch learner's interleaved tick (the learners' rates and
shares of their limits, Table 3's time, the env kernels against their limit, Gymnasium and numpy),
from the files of a protocol folder: `bench.csv` (scripts/bench_interleaved.sh,
the builds `before` and `after`; rates are the `after` build's medians over the rounds, the
learner-over-learner ratio the median and range of the same-round ratios), `limit.csv`
(scripts/zen3_limit.py with the `after` build), `table3-time.csv`, `classic-cartpole.json`
(scripts/bench_classic_envs.py --only cartpole --envs 65536) and `speed-FrozenLake-v1.json`,
`speed-Taxi-v4.json` (scripts/toy_text_numpy.py --rounds N), with each source's machine (the CPU
family and model `ftql bench --json` records) and date where the file holds them.
"""

import argparse
import csv
import json
import os
import statistics


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--dir", default="results/zen3")
    ap.add_argument("--protocol", action="store_true",
                    help="the tick's goals, from a protocol folder (see above)")
    a = ap.parse_args()
    if a.protocol:
        return protocol_targets(a.dir)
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


def protocol_targets(d):
    """The tick's goals (see the module docs), printed as Markdown; targets.csv beside them."""
    path = lambda f: os.path.join(d, f)
    bench = list(csv.DictReader(open(path("bench.csv"))))
    after = [r for r in bench if r["build"] == "after"]
    rounds = sorted({r["round"] for r in after}, key=int)

    def rate(env, workload, col="threads_2"):
        return statistics.median(float(r[col]) for r in after
                                 if r["env"] == env and r["workload"] == workload)

    lim = {(r["env"], r["workload"]): float(r["limit_per_s"]) for r in csv.DictReader(open(path("limit.csv")))}
    rows = []

    def target(name, measured, spread, goal, unit, source, machine, at_limit=None):
        rows.append({"target": name, "measured": measured, "range": spread, "goal": goal, "unit": unit,
                     "met": "yes" if measured >= goal else "no", "at_limit": at_limit,
                     "source": source, "machine": machine})

    cp = json.load(open(path("classic-cartpole.json")))
    m = cp["ftql_machine"]
    here = f"family {m['cpu_family']} model {m['cpu_model']}, {cp['date']}"
    n = len(rounds)
    g = 1e9
    target("Mountain Car batch learner, 2 cores", rate("mountaincar", "batch_learner") / g, "", 0.3,
           "G learner-steps/s", f"bench.csv ({n} rounds)", here, lim[("mountaincar", "batch-learner")] / g)
    same = {}
    for r in after:
        if r["env"] == "mountaincar":
            same.setdefault(r["round"], {})[r["workload"]] = float(r["threads_1"])
    rs = [v["batch_learner"] / v["scalar_learner"] for v in same.values()]
    target("Mountain Car batch learner / scalar learner, 1 core", statistics.median(rs),
           f"{min(rs):.2f}–{max(rs):.2f}", 4.0, "×", f"bench.csv ({n} rounds)", here)
    t3 = [float(r["seconds"]) for r in csv.DictReader(open(path("table3-time.csv"))) if r["build"] == "after"]
    # Lower is better: the share of the goal met is goal / seconds.
    rows.append({"target": "`ftql table3 --seeds 10000`", "measured": statistics.median(t3),
                 "range": f"{min(t3):.0f}–{max(t3):.0f}" if len(t3) > 1 else "", "goal": 80, "unit": "s",
                 "met": "yes" if statistics.median(t3) <= 80 else "no", "at_limit": None,
                 "source": f"table3-time.csv ({len(t3)} runs)", "machine": here})
    for env in ["cartpole", "acrobot"]:
        share = rate(env, "batch_learner") / lim[(env, "batch-learner")]
        target(f"{env} batch learner, share of its limit", 100 * share, "", 65, "%",
               "bench.csv, limit.csv", here, 100)
    target("Mountain Car batch env, 2 cores", rate("mountaincar", "batch_env") / g, "", 0.8,
           "G car-steps/s", f"bench.csv ({n} rounds)", here, lim[("mountaincar", "batch-env")] / g)
    (key, r), = cp["same_round_ratios"]["cartpole"].items()
    gym_rate = cp["median"]["cartpole"][key.split(" / ", 1)[1]]
    target("CartPole batch env / Gymnasium CartPoleVectorEnv (N = 65536), 2 cores", r["median"],
           f"{r['min']:.1f}–{r['max']:.1f}", 30, "×", f"classic-cartpole.json ({len(r['rounds'])} rounds)", here,
           lim[("cartpole", "batch-env")] / gym_rate)
    for env in ["FrozenLake-v1", "Taxi-v4"]:
        f = f"speed-{env}.json"
        t = json.load(open(path(f)))
        rs = [x["ftql_batch_env_steps_per_s"] / x["numpy_steps_per_s"] for x in t["rounds"]]
        mm = t["ftql_bench"]["machine"]
        target(f"{env} batch env / numpy-vectorised step (N = {t['envs']}), 2 cores", t["ratio"],
               f"{min(rs):.1f}–{max(rs):.1f}", 20, "×", f"{f} ({len(rs)} rounds)",
               f"family {mm['cpu_family']} model {mm['cpu_model']}")
    with open(path("targets.csv"), "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    print("# The batch learner's tick: its speed goals on this machine\n")
    print(f"Made by `scripts/zen3_targets.py --protocol --dir {d}` from the files named in the "
          "`from` column. Rates are medians over the rounds; ranges are the least and most "
          "same-round ratio (or run). `at the limit` is what the workload's limit (`limit.csv`: "
          "its instruction mix on the Zen 3 port model, every core at the measured clock) would "
          "give, where the target is a rate it bounds.\n")
    print("| target | measured | range | goal | unit | met | at the limit | from | machine |")
    print("|---|---:|---|---:|---|---|---:|---|---|")
    for r in rows:
        lim_s = "–" if r["at_limit"] is None else f"{r['at_limit']:.3g}"
        print(f"| {r['target']} | {r['measured']:.4g} | {r['range']} | {r['goal']:g} | {r['unit']} | "
              f"{r['met']} | {lim_s} | `{r['source']}` | {r['machine']} |")


if __name__ == "__main__":
    main()
