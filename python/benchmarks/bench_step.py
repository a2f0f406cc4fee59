"""Random-action stepping from Python, car-steps per second, measured in one run:

- ftql.MountainCarVectorEnv, mode "fast" (SIMD lanes, polynomial cos; fresh arrays per step, and
  with copy=False its own arrays) and "exact" (C library cos);
- gymnasium.vector.SyncVectorEnv of gymnasium.make("MountainCar-v0") (Gymnasium's own);
- a hand-vectorised numpy loop of the same dynamics (with autoreset);
- envpool's MountainCar-v0, if it imports.

Each step is one Python call with an int64 action array in and the observation, reward and flag
arrays out. Actions are drawn beforehand (16 arrays, cycled), so the generator's cost is not
counted; the arrays still cross the boundary every call. Median of `--reps` timed blocks.

Usage: python python/benchmarks/bench_step.py [--reps 5] [--sizes 1,64,1024,65536] [--json out.json]
"""

import argparse
import json
import os
import platform
import statistics
import time

import gymnasium as gym
import numpy as np

import ftql


def steps_for(n):
    # Enough car-steps per block to time well, few enough that slow envs finish.
    return max(20, min(20000, 4_000_000 // n))


def time_env(step, reset, n, reps, actions):
    reset()
    k = steps_for(n)
    for i in range(5):
        step(actions[i % len(actions)])
    rates = []
    for _ in range(reps):
        t0 = time.perf_counter()
        for i in range(k):
            step(actions[i % len(actions)])
        dt = time.perf_counter() - t0
        rates.append(n * k / dt)
    return statistics.median(rates)


class NumpyCars:
    """The MountainCar-v0 dynamics over arrays, with next-step-free autoreset (a fair numpy loop)."""

    def __init__(self, n, seed=0):
        self.n = n
        self.rng = np.random.default_rng(seed)
        self.pos = self.rng.uniform(-0.6, -0.4, n)
        self.vel = np.zeros(n)
        self.t = np.zeros(n, dtype=np.int64)

    def step(self, a):
        v = self.vel + (a - 1) * 0.001 + np.cos(3 * self.pos) * (-0.0025)
        np.clip(v, -0.07, 0.07, out=v)
        p = self.pos + v
        np.clip(p, -1.2, 0.6, out=p)
        v[(p == -1.2) & (v < 0)] = 0.0
        self.t += 1
        term = (p >= 0.5) & (v >= 0)
        trunc = self.t >= 200
        done = term | trunc
        if done.any():
            k = int(done.sum())
            p[done] = self.rng.uniform(-0.6, -0.4, k)
            v[done] = 0.0
            self.t[done] = 0
        self.pos, self.vel = p, v
        obs = np.stack([p, v], axis=1).astype(np.float32)
        return obs, np.full(self.n, -1.0), term, trunc


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--sizes", default="1,64,1024,65536")
    ap.add_argument("--json")
    ap.add_argument("--envpool-only", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    sizes = [int(s) for s in args.sizes.split(",")]
    try:
        import envpool  # noqa: F401
    except ImportError:
        envpool = None
    if args.envpool_only:
        # Its own process: envpool's worker threads keep running after its env is gone, and would
        # slow every measurement taken after it in the same process.
        n = sizes[0]
        rng = np.random.default_rng(1)
        actions = [rng.integers(0, 3, size=n).astype(np.int64) for _ in range(16)]
        e = envpool.make_gymnasium("MountainCar-v0", num_envs=n)
        print(json.dumps(time_env(e.step, e.reset, n, args.reps, actions)))
        return
    results = []
    for n in sizes:
        rng = np.random.default_rng(1)
        actions = [rng.integers(0, 3, size=n).astype(np.int64) for _ in range(16)]
        row = {"n": n}
        for mode in ("fast", "exact"):
            env = ftql.MountainCarVectorEnv(n, mode=mode)
            row[f"ftql_{mode}"] = time_env(env.step, lambda: env.reset(seed=0), n, args.reps, actions)
        env = ftql.MountainCarVectorEnv(n, mode="fast", copy=False)
        row["ftql_fast_nocopy"] = time_env(env.step, lambda: env.reset(seed=0), n, args.reps, actions)
        if n <= 1024:
            sync = gym.vector.SyncVectorEnv([lambda: gym.make("MountainCar-v0") for _ in range(n)])
            row["gymnasium_sync"] = time_env(sync.step, lambda: sync.reset(seed=0), n, max(1, args.reps // 2), actions)
        else:
            row["gymnasium_sync"] = None  # minutes per block at this size; the N = 1024 rate is its ceiling
        cars = NumpyCars(n)
        row["numpy_loop"] = time_env(cars.step, lambda: None, n, args.reps, actions)
        if envpool is not None:
            import subprocess
            import sys
            out = subprocess.run([sys.executable, __file__, "--envpool-only", "--sizes", str(n), "--reps",
                                  str(args.reps)], check=True, capture_output=True, text=True).stdout
            row["envpool"] = json.loads(out.strip().splitlines()[-1])
        else:
            row["envpool"] = None
        results.append(row)
        print(json.dumps(row), flush=True)
    meta = {"python": platform.python_version(), "numpy": np.__version__, "gymnasium": gym.__version__,
            "ftql": ftql.__version__, "cpus": os.cpu_count(), "reps": args.reps}
    print("\n| N | ftql fast | ftql fast, copy=False | ftql exact | Gymnasium SyncVectorEnv | numpy loop | envpool |")
    print("|---|---|---|---|---|---|---|")
    f = lambda x: "–" if x is None else (f"{x / 1e6:.1f} M" if x >= 1e6 else f"{x / 1e3:.1f} k")
    for r in results:
        print(f"| {r['n']} | {f(r['ftql_fast'])} | {f(r['ftql_fast_nocopy'])} | {f(r['ftql_exact'])} | {f(r['gymnasium_sync'])} | "
              f"{f(r['numpy_loop'])} | {f(r['envpool'])} |")
    print(json.dumps(meta))
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"meta": meta, "rows": results}, fh, indent=1)


if __name__ == "__main__":
    main()
