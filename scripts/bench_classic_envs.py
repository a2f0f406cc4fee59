#!/usr/bin/env python3
"""CartPole-v1 and Acrobot-v1 steps/s: ftql beside Gymnasium, measured in one run.

For each environment, interleaved `--reps` times:

- `ftql bench --env E --json --reps 1`: ftql's scalar env, batch env (SIMD lanes, random actions,
  auto-reset), scalar learner and batch learner, on 1 thread and all cores;
- Gymnasium's own vector env, random actions, autoreset: CartPole's native numpy
  `CartPoleVectorEnv` (`gymnasium.make_vec(..., vectorization_mode="vector_entry_point")`), and for
  Acrobot, which has none, a `SyncVectorEnv` (`vectorization_mode="sync"`), at `--envs` sub-envs.

Actions are drawn beforehand (16 arrays, cycled) so the generator's cost is not counted. Medians
are reported, and for ftql's batch env on all cores over Gymnasium the same-round ratios (median,
least, most: a noisy machine moves both sides of a round alike); the JSON keeps every sample.
Usage:

    python3 scripts/bench_classic_envs.py [--reps 5] [--envs 1024] [--ftql target/release/ftql]
        [--json results/throughput-envs.json] [--only cartpole]
"""

import argparse
import json
import platform
import statistics
import subprocess
import time

import gymnasium as gym
import numpy as np


def gym_rate(env_id, mode, n, steps):
    env = gym.make_vec(env_id, num_envs=n, vectorization_mode=mode)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    acts = [rng.integers(env.single_action_space.n, size=n) for _ in range(16)]
    for i in range(5):
        env.step(acts[i % 16])
    t = time.perf_counter()
    for i in range(steps):
        env.step(acts[i % 16])
    dt = time.perf_counter() - t
    env.close()
    return n * steps / dt


def ftql_rates(binary, env):
    out = subprocess.run(
        [binary, "bench", "--env", env, "--json", "--reps", "1"],
        check=True, capture_output=True, text=True,
    ).stdout
    r = json.loads(out)
    return {
        f"{w} {t}": r[w]["threads_1" if t == "1 thread" else "threads_all"]
        for w in ["scalar_env", "batch_env", "scalar_learner", "batch_learner"]
        for t in ["1 thread", "all cores"]
    }, r["machine"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--envs", type=int, default=1024, help="sub-envs of Gymnasium's vector env")
    ap.add_argument("--ftql", default="target/release/ftql")
    ap.add_argument("--json", default=None)
    ap.add_argument("--only", choices=["cartpole", "acrobot"], help="measure one environment only")
    a = ap.parse_args()
    if a.reps < 1 or a.envs < 1:
        ap.error("--reps and --envs must be at least 1")
    gyms = {
        "cartpole": ("CartPole-v1", "vector_entry_point", "CartPoleVectorEnv (numpy)"),
        "acrobot": ("Acrobot-v1", "sync", "SyncVectorEnv"),
    }
    if a.only:
        gyms = {a.only: gyms[a.only]}
    samples = {e: {} for e in gyms}
    machine = None
    for rep in range(a.reps):
        for env, (gid, mode, label) in gyms.items():
            steps = 400 if mode == "vector_entry_point" else 20
            samples[env].setdefault(f"gymnasium {label}, {a.envs} envs", []).append(
                gym_rate(gid, mode, a.envs, steps))
            rates, machine = ftql_rates(a.ftql, env)
            for k, v in rates.items():
                samples[env].setdefault("ftql " + k, []).append(v)
        print(f"rep {rep + 1}/{a.reps} done", flush=True)
    ratios = {}
    for env, smp in samples.items():
        gym_key = next(k for k in smp if k.startswith("gymnasium"))
        rs = [f / g for f, g in zip(smp["ftql batch_env all cores"], smp[gym_key])]
        ratios[env] = {"ftql batch_env all cores / " + gym_key: {
            "median": statistics.median(rs), "min": min(rs), "max": max(rs), "rounds": rs}}
    report = {
        "reps": a.reps,
        "date": time.strftime("%Y-%m-%d", time.gmtime()),
        "gymnasium": gym.__version__,
        "numpy": np.__version__,
        "python": platform.python_version(),
        "ftql_machine": machine,
        "median": {e: {k: statistics.median(v) for k, v in s.items()} for e, s in samples.items()},
        "same_round_ratios": ratios,
        "samples": samples,
    }
    for env, med in report["median"].items():
        print(f"\n{env}")
        for k, v in med.items():
            print(f"  {k:45} {v / 1e6:10.3f} M steps/s")
        for k, r in ratios[env].items():
            print(f"  {k}: {r['median']:.1f}x [{r['min']:.1f}-{r['max']:.1f}], {len(r['rounds'])} rounds")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(report, f, indent=1)
        print(f"wrote {a.json}")


if __name__ == "__main__":
    main()
