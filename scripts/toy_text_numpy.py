#!/usr/bin/env python3
"""A numpy-vectorised step of the toy-text tasks, the baseline of issue 33's speed goal
(docs#toy-text): N copies of a task stepped at once from Gymnasium's own `env.P`, padded into
arrays (prob, next, reward, terminated of up to three outcomes per state and action), with one
uniform draw per copy and step compared with the running sum of the probabilities as
`categorical_sample` does, random actions, and the start distribution's draw on every ended copy.

Prints one JSON object: env steps/s of this script and of `ftql bench --env E --json`'s batch env
(2 threads), measured one after the other in the same run, and their ratio. With `--rounds N` the
two alternate N times (a noisy machine drifts): the steps/s are the medians, the ratio is the
median of the same-round ratios, and every round is kept under `rounds`.

    python3 scripts/toy_text_numpy.py --env FrozenLake-v1 [--envs 65536] [--steps 200] [--rounds 1] [--ftql PATH]
    python3 scripts/toy_text_numpy.py --table results/toy-text   # speed.csv from its speed-*.json

`--table DIR` writes DIR/speed.csv, one row per `speed-*.json` there (the tables
results/throughput.md shows): the numpy and ftql steps/s, their ratio and its range over the
rounds, ftql's batch env on one thread and batch learner on both, and the CPU family and model
`ftql bench --json` recorded; and DIR/speed.md, the same as a Markdown table.
"""

import argparse
import csv
import json
import pathlib
import statistics
import subprocess
import time

import gymnasium as gym
import numpy as np

NAMES = {"FrozenLake-v1": "frozenlake", "FrozenLake8x8-v1": "frozenlake8x8",
         "CliffWalking-v1": "cliffwalking", "CliffWalkingSlippery-v1": "cliffwalkingslippery",
         "Taxi-v4": "taxi"}


def tables(env):
    P = env.unwrapped.P
    ns, na = len(P), len(P[0])
    prob = np.zeros((ns, na, 3))
    nxt = np.zeros((ns, na, 3), dtype=np.int64)
    rew = np.zeros((ns, na, 3))
    term = np.zeros((ns, na, 3), dtype=bool)
    for s in range(ns):
        for a in range(na):
            for i, (p, s2, r, t) in enumerate(P[s][a]):
                prob[s, a, i], nxt[s, a, i], rew[s, a, i], term[s, a, i] = p, s2, r, t
    return np.cumsum(prob, axis=2), nxt, rew, term, np.cumsum(env.unwrapped.initial_state_distrib)


def run(env_id, n, steps, limit):
    cdf, nxt, rew, term, start_cdf = tables(gym.make(env_id))
    na = cdf.shape[1]
    rng = np.random.default_rng(0)
    s = np.searchsorted(start_cdf, rng.random(n), side="right")
    t = np.zeros(n, dtype=np.int64)
    t0 = time.perf_counter()
    for _ in range(steps):
        a = rng.integers(na, size=n)
        u = rng.random(n)
        c = cdf[s, a]
        i = np.argmax(c > u[:, None], axis=1)
        _reward = rew[s, a, i]  # what a learner would read: computed, as the step must
        done = term[s, a, i]
        s = nxt[s, a, i]
        t += 1
        done |= t >= limit
        k = np.flatnonzero(done)
        s[k] = np.searchsorted(start_cdf, rng.random(k.size), side="right")
        t[k] = 0
    return n * steps / (time.perf_counter() - t0)


def table(folder):
    rows = []
    for f in sorted(folder.glob("speed-*.json")):
        d = json.loads(f.read_text())
        b = d["ftql_bench"]
        # The same-round ratios' range (one round: the ratio itself).
        rs = [r["ftql_batch_env_steps_per_s"] / r["numpy_steps_per_s"] for r in d.get("rounds", [d])]
        rows.append([d["env"], d["envs"], f"{d['numpy_steps_per_s'] / 1e6:.1f}",
                     f"{d['ftql_batch_env_steps_per_s'] / 1e6:.1f}", f"{d['ratio']:.1f}",
                     f"{b['batch_env']['threads_1'] / 1e6:.1f}", f"{b['batch_learner']['threads_all'] / 1e6:.1f}",
                     len(rs), f"{min(rs):.1f}", f"{max(rs):.1f}",
                     b["machine"].get("cpu_family"), b["machine"].get("cpu_model")])
    if not rows:
        raise SystemExit(f"no speed-*.json in {folder}")
    with open(folder / "speed.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["env", "envs", "numpy_msps", "ftql_batch_env_msps", "ratio", "ftql_batch_env_1_thread_msps",
                    "ftql_batch_learner_msps", "rounds", "ratio_min", "ratio_max", "cpu_family", "cpu_model"])
        w.writerows(rows)
    # The same as a table to read (M env steps/s; ratio: the median same-round one, and its range).
    md = ["| task | numpy | ftql batch env, 2 threads | ratio | ratio's range | rounds | batch env, 1 thread "
          "| batch learner, 2 threads | CPU family, model |", "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        md.append(f"| {r[0]} | {r[2]} | {r[3]} | {r[4]}× | {r[8]}–{r[9]}× | {r[7]} | {r[5]} | {r[6]} | "
                  f"{r[10]}, {r[11]} |")
    (folder / "speed.md").write_text("\n".join(md) + "\n")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--env", choices=sorted(NAMES), default="FrozenLake-v1")
    ap.add_argument("--envs", type=int, default=65536)
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--rounds", type=int, default=1, help="numpy and ftql alternated this many times")
    ap.add_argument("--ftql", default="target/release/ftql")
    ap.add_argument("--table", metavar="DIR", help="write DIR/speed.csv from DIR/speed-*.json and stop")
    a = ap.parse_args()
    if a.table:
        return table(pathlib.Path(a.table))
    if a.rounds < 1:
        ap.error(f"--rounds {a.rounds}: must be at least 1")
    limit = gym.make(a.env).spec.max_episode_steps or 1_000_000
    rounds = []
    for _ in range(a.rounds):
        numpy_sps = run(a.env, a.envs, a.steps, limit)
        out = subprocess.run([a.ftql, "bench", "--env", NAMES[a.env], "--json", "--reps", "3"],
                             capture_output=True, text=True, check=True)
        bench = json.loads(out.stdout)
        rounds.append({"numpy_steps_per_s": numpy_sps, "ftql_batch_env_steps_per_s": bench["batch_env"]["threads_all"],
                       "ftql_bench": bench})
    med = lambda f: statistics.median(f(r) for r in rounds)
    # The round whose ratio is the median one (the lower middle for an even count) gives the bench.
    ratios = sorted(rounds, key=lambda r: r["ftql_batch_env_steps_per_s"] / r["numpy_steps_per_s"])
    print(json.dumps({"env": a.env, "envs": a.envs,
                      "numpy_steps_per_s": med(lambda r: r["numpy_steps_per_s"]),
                      "ftql_batch_env_steps_per_s": med(lambda r: r["ftql_batch_env_steps_per_s"]),
                      "ratio": med(lambda r: r["ftql_batch_env_steps_per_s"] / r["numpy_steps_per_s"]),
                      "ftql_bench": ratios[(len(ratios) - 1) // 2]["ftql_bench"],
                      "rounds": [{k: v for k, v in r.items() if k != "ftql_bench"} for r in rounds]}, indent=1))

if __name__ == "__main__":
    main()
