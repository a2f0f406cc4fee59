#!/usr/bin/env python3
"""ftql's zoo DQN against Stable-Baselines3's in env steps per second, one core each, interleaved
in one run (issue 32's target: ftql at least 3.5 times SB3).

    /tmp/sb3env/bin/python scripts/zoo_speed.py [--env mountaincar] [--steps 20000] [--reps 3]
        [--ftql target/release/ftql] [--json results/zen3/zoo-speed.json]

Each repetition trains, one after the other:
- `ftql run --algo dqn --preset zoo --env E --total-steps T --eval-episodes 0 --threads 1`, whose
  summary line gives its env steps and the training's wall time;
- SB3's DQN with the zoo's settings for E (the `ZOO` table of scripts/sb3_zoo_dqn.py, the same as
  ftql's `--preset zoo`), `learn(total_timesteps=T)` with torch on one thread.
Both run T env steps with the zoo's training schedule (learning from step `learning_starts` on), so
the rate is T over the training's wall time. Medians are reported; the JSON keeps every sample and
the versions. Needs stable-baselines3, gymnasium and torch (the venv of sb3_zoo_dqn.py).
"""

import argparse
import json
import os
import platform
import re
import statistics
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from sb3_zoo_dqn import ZOO  # noqa: E402


def ftql_rate(binary, env, steps, seed):
    # The run's summary line: "N env steps, M gradient steps in X s: R env steps/s, ..."
    with tempfile.TemporaryDirectory() as d:
        out = subprocess.run([binary, "run", "--algo", "dqn", "--preset", "zoo", "--env", env,
                              "--total-steps", str(steps), "--eval-episodes", "0", "--threads", "1",
                              "--seed", str(seed), "--out", os.path.join(d, "run.csv")],
                             check=True, capture_output=True, text=True)
    m = re.search(r"(\d+) env steps, \d+ gradient steps in ([0-9.]+) s", out.stdout + out.stderr)
    if not m:
        raise SystemExit(f"no summary line in ftql's output:\n{out.stdout}{out.stderr}")
    return int(m.group(1)) / float(m.group(2))


def sb3_rate(env, steps, seed):
    import gymnasium as gym
    from stable_baselines3 import DQN

    zoo = ZOO[env]
    model = DQN("MlpPolicy", gym.make(zoo["id"]), seed=seed, verbose=0, device="cpu", **zoo["kwargs"])
    t = time.perf_counter()
    model.learn(total_timesteps=steps)
    return model.num_timesteps / (time.perf_counter() - t)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--env", choices=sorted(ZOO), default="mountaincar")
    ap.add_argument("--steps", type=int, default=20_000)
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--ftql", default="target/release/ftql")
    ap.add_argument("--json")
    a = ap.parse_args()
    if a.reps < 1 or a.steps <= ZOO[a.env]["kwargs"]["learning_starts"]:
        ap.error(f"--reps must be at least 1 and --steps above learning_starts "
                 f"({ZOO[a.env]['kwargs']['learning_starts']}); got {a.reps} and {a.steps}")
    import gymnasium
    import stable_baselines3
    import torch

    torch.set_num_threads(1)
    samples = {"ftql": [], "sb3": []}
    for rep in range(a.reps):
        samples["ftql"].append(ftql_rate(a.ftql, a.env, a.steps, rep))
        samples["sb3"].append(sb3_rate(a.env, a.steps, rep))
        print(f"rep {rep + 1}/{a.reps}: ftql {samples['ftql'][-1]:.0f}, sb3 {samples['sb3'][-1]:.0f} "
              "env steps/s", file=sys.stderr)
    ratios = [f / s for f, s in zip(samples["ftql"], samples["sb3"])]
    report = {
        "env": a.env, "steps": a.steps, "reps": a.reps,
        "median": {k: statistics.median(v) for k, v in samples.items()},
        "ratio_median": statistics.median(ratios), "ratios": ratios, "samples": samples,
        "versions": {"stable_baselines3": stable_baselines3.__version__, "torch": torch.__version__,
                     "gymnasium": gymnasium.__version__, "python": platform.python_version()},
        "cpu": platform.processor() or platform.machine(),
    }
    print(json.dumps({k: report[k] for k in ("median", "ratio_median")}, indent=1))
    if a.json:
        tmp = a.json + ".tmp"
        with open(tmp, "w") as f:
            json.dump(report, f, indent=1)
        os.replace(tmp, a.json)


if __name__ == "__main__":
    main()
