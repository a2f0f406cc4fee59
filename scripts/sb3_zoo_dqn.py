#!/usr/bin/env python3
"""Stable-Baselines3's DQN with rl-baselines3-zoo 2.9.2's settings on MountainCar-v0, CartPole-v1 or
Acrobot-v1,
measured the way `ftql run --algo dqn --preset zoo --seeds N --out` measures ftql's (issue 20):
one row per seed with the first successful training episode (docs#success: CartPole balances
to the 500-step limit, Acrobot terminates before it), the environment steps and the wall time to
it, and the greedy evaluation (100 episodes, `deterministic=True`): mean return and success rate.

    python3 -m venv /tmp/sb3env
    /tmp/sb3env/bin/pip install "stable-baselines3==2.9.2" "gymnasium==1.4.0" torch
    /tmp/sb3env/bin/python scripts/sb3_zoo_dqn.py --env cartpole --seeds 10 \
        --out results/cartpole/dqn/sb3-seeds.csv

The hyper-parameters are the zoo's `hyperparams/dqn.yml` entries, copied here (docs#deep-learners-on-cartpole-and-acrobot) so
the script needs no zoo install; the zoo wraps the env in a Monitor and nothing else for these
tasks (no normalisation, one env). torch runs on one thread (`torch.set_num_threads(1)`), as
ftql runs one seed per thread. Seeds: SB3's `seed=s` (its numpy, torch and env seeding), so SB3's
seed s is not ftql's seed s: only the distributions compare. Evaluation episodes reset a
separate env seeded with 10_000 + s.
"""

import argparse
import csv
import sys
import time

ZOO = {
    # The zoo's MountainCar-v0 entry (results/dqn/README.md lists the same values as ftql's
    # `--preset zoo`).
    "mountaincar": dict(
        id="MountainCar-v0",
        n_timesteps=120_000,
        kwargs=dict(
            learning_rate=4e-3,
            batch_size=128,
            buffer_size=10_000,
            learning_starts=1000,
            gamma=0.98,
            target_update_interval=600,
            train_freq=16,
            gradient_steps=8,
            exploration_fraction=0.2,
            exploration_final_eps=0.07,
            policy_kwargs=dict(net_arch=[256, 256]),
        ),
    ),
    "cartpole": dict(
        id="CartPole-v1",
        n_timesteps=50_000,
        kwargs=dict(
            learning_rate=2.3e-3,
            batch_size=64,
            buffer_size=100_000,
            learning_starts=1000,
            gamma=0.99,
            target_update_interval=10,
            train_freq=256,
            gradient_steps=128,
            exploration_fraction=0.16,
            exploration_final_eps=0.04,
            policy_kwargs=dict(net_arch=[256, 256]),
        ),
    ),
    "acrobot": dict(
        id="Acrobot-v1",
        n_timesteps=100_000,
        kwargs=dict(
            learning_rate=6.3e-4,
            batch_size=128,
            buffer_size=50_000,
            learning_starts=0,
            gamma=0.99,
            target_update_interval=250,
            train_freq=4,
            gradient_steps=-1,
            exploration_fraction=0.12,
            exploration_final_eps=0.1,
            policy_kwargs=dict(net_arch=[256, 256]),
        ),
    ),
}

COLUMNS = [
    "seed",
    "first_success_episode",
    "steps_to_first_success",
    "wall_ns_to_first_success",
    "total_steps",
    "episodes",
    "wall_ns",
    "eval_mean_return",
    "eval_success_rate",
]


def success(env: str, terminated: bool, truncated: bool) -> bool:
    """CartPole succeeds by reaching the time limit; Mountain Car (reaching the top) and Acrobot
    (the swing-up) by terminating before it."""
    return (truncated and not terminated) if env == "cartpole" else terminated


def run_seed(env: str, seed: int, eval_episodes: int):
    import gymnasium as gym
    import torch
    from stable_baselines3 import DQN
    from stable_baselines3.common.callbacks import BaseCallback

    torch.set_num_threads(1)
    zoo = ZOO[env]

    class FirstSuccess(BaseCallback):
        """Counts finished training episodes and notes the first successful one."""

        def __init__(self):
            super().__init__()
            self.episodes = 0
            self.first = None
            self.start = time.perf_counter_ns()

        def _on_step(self) -> bool:
            for done, info in zip(self.locals["dones"], self.locals["infos"]):
                if not done:
                    continue
                self.episodes += 1
                # The vec env's auto-reset hides the flags: TimeLimit.truncated marks a
                # truncation, and a done without it is a termination.
                truncated = bool(info.get("TimeLimit.truncated", False))
                if self.first is None and success(env, not truncated, truncated):
                    self.first = (
                        self.episodes,
                        self.num_timesteps,
                        time.perf_counter_ns() - self.start,
                    )
            return True

    train_env = gym.make(zoo["id"])
    model = DQN("MlpPolicy", train_env, seed=seed, verbose=0, device="cpu", **zoo["kwargs"])
    cb = FirstSuccess()
    start = time.perf_counter_ns()
    model.learn(total_timesteps=zoo["n_timesteps"], callback=cb)
    wall = time.perf_counter_ns() - start

    eval_env = gym.make(zoo["id"])
    obs, _ = eval_env.reset(seed=10_000 + seed)
    total, successes = 0.0, 0
    for _ in range(eval_episodes):
        ret = 0.0
        while True:
            action, _ = model.predict(obs, deterministic=True)
            obs, r, term, trunc, _ = eval_env.step(int(action))
            ret += float(r)
            if term or trunc:
                successes += success(env, term, trunc)
                obs, _ = eval_env.reset()
                break
        total += ret
    first = cb.first or (None, None, None)
    return {
        "seed": seed,
        "first_success_episode": first[0],
        "steps_to_first_success": first[1],
        "wall_ns_to_first_success": first[2],
        "total_steps": model.num_timesteps,
        "episodes": cb.episodes,
        "wall_ns": wall,
        "eval_mean_return": total / eval_episodes,
        "eval_success_rate": successes / eval_episodes,
    }


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--env", choices=sorted(ZOO), required=True)
    p.add_argument("--seeds", type=int, default=10, help="seeds 0..N-1 (default 10)")
    p.add_argument("--seed", type=int, default=0, help="first seed (default 0)")
    p.add_argument("--eval-episodes", type=int, default=100)
    p.add_argument("--out", required=True, help="CSV file, one row per seed (written at the end)")
    a = p.parse_args()
    if a.seeds < 1 or a.eval_episodes < 1:
        p.error(f"--seeds {a.seeds} and --eval-episodes {a.eval_episodes} must be at least 1")
    import gymnasium
    import stable_baselines3
    import torch

    print(
        f"stable-baselines3 {stable_baselines3.__version__}, torch {torch.__version__}, "
        f"gymnasium {gymnasium.__version__}: {ZOO[a.env]['id']}, {a.seeds} seeds",
        file=sys.stderr,
    )
    rows = []
    for s in range(a.seed, a.seed + a.seeds):
        r = run_seed(a.env, s, a.eval_episodes)
        print(
            f"seed {s}: first success episode {r['first_success_episode']}, eval return "
            f"{r['eval_mean_return']:.2f}, success {r['eval_success_rate']:.2f}, "
            f"{r['wall_ns'] / 1e9:.1f} s",
            file=sys.stderr,
        )
        rows.append(r)
    tmp = a.out + ".tmp"
    with open(tmp, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=COLUMNS)
        w.writeheader()
        for r in rows:
            w.writerow({k: ("" if v is None else v) for k, v in r.items()})
    import os

    os.replace(tmp, a.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
