#!/usr/bin/env python3
"""A network trained by ftql, kept, and run by Stable-Baselines3 and PyTorch (issue 21).

For each case below the script
1. trains with the CLI and saves the network: `ftql run ... --save-model FILE`;
2. re-runs the training's final evaluation from the file: `ftql eval --model FILE`, and
   checks that it prints the training run's lines;
3. opens the file with `safetensors.numpy` and `safetensors.torch`;
4. loads it into an SB3 `DQN` (`ftql.load(FILE).to_sb3()`) and compares SB3's greedy actions
   (`predict(obs, deterministic=True)`) and Q values with ftql's on 1,000 observations from
   Gymnasium episodes (a mix of random actions and the model's own), and
5. evaluates SB3's policy with SB3's own `evaluate_policy` on `gymnasium.make(ENV)`.

It prints a Markdown report and writes its figures to `OUT/sb3-check.csv`, one row a model (the
data that results/models/README.md states, checked by scripts/check_claims.py), and exits 1 if
any check fails.

    /tmp/sb3env/bin/pip install "stable-baselines3==2.9.2" torch "./python[test]"
    /tmp/sb3env/bin/python scripts/sb3_export_check.py --ftql target/release/ftql \
        --out results/models

Needs stable-baselines3, torch, safetensors and the ftql package in the running Python.
"""

import argparse
import pathlib
import subprocess
import sys
import time

import gymnasium as gym
import numpy as np

CASES = [
    # (file name, ftql run flags): the zoo's CartPole DQN as `ftql run` trains it (results/cartpole/dqn);
    # dueling networks, whose head SB3's DQN has no counterpart for (folded into one layer): the
    # zoo's settings on CartPole, and a short run on Acrobot (20,000 steps: a check of the mapping
    # on another input width and action count, not of learning).
    ("cartpole-dqn-zoo", ["--env", "cartpole", "--algo", "dqn", "--preset", "zoo", "--seed", "0"]),
    ("cartpole-dueling-dqn-zoo", ["--env", "cartpole", "--algo", "dueling-dqn", "--preset", "zoo", "--seed", "1"]),
    ("acrobot-dueling-dqn", ["--env", "acrobot", "--algo", "dueling-dqn", "--total-steps", "20000",
                             "--seed", "1"]),
]


def observations(model, env_id, n, seed):
    """`n` observations from Gymnasium episodes: half the actions the model's, half random."""
    env = gym.make(env_id)
    rng = np.random.default_rng(seed)
    obs, _ = env.reset(seed=seed)
    rows = []
    while len(rows) < n:
        rows.append(obs)
        a = int(model.predict(obs)[0]) if rng.random() < 0.5 else int(rng.integers(env.action_space.n))
        obs, _, term, trunc, _ = env.step(a)
        if term or trunc:
            obs, _ = env.reset()
    return np.array(rows, dtype=np.float32)


def eval_lines(text):
    return [l for l in text.splitlines() if "greedy evaluation" in l or "under perturbations" in l]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ftql", default="target/release/ftql", help="the ftql binary")
    ap.add_argument("--out", type=pathlib.Path, default=pathlib.Path("results/models"),
                    help="folder for the model files")
    a = ap.parse_args()
    import ftql
    import stable_baselines3
    import torch
    from safetensors.numpy import load_file as load_numpy
    from safetensors.torch import load_file as load_torch
    from stable_baselines3.common.evaluation import evaluate_policy

    torch.set_num_threads(1)
    a.out.mkdir(parents=True, exist_ok=True)
    ok = True
    print(f"ftql {ftql.__version__}, stable-baselines3 {stable_baselines3.__version__}, torch {torch.__version__}, "
          f"gymnasium {gym.__version__}, numpy {np.__version__}\n")
    print("| model | trained | `ftql eval` = training's evaluation | safetensors numpy / torch | "
          "SB3 actions = ftql's (1,000 obs) | max abs Q difference | SB3 `evaluate_policy` (100 ep.) |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    rows = []
    for name, flags in CASES:
        path = a.out / f"{name}.safetensors"
        t0 = time.time()
        train = subprocess.run([a.ftql, "run", *flags, "--save-model", str(path)], check=True,
                               capture_output=True, text=True).stdout
        wall = time.time() - t0
        ev = subprocess.run([a.ftql, "eval", "--model", str(path)], check=True, capture_output=True, text=True).stdout
        same_eval = eval_lines(ev) == eval_lines(train) and "is the same" in ev
        tensors_np, tensors_pt = load_numpy(str(path)), load_torch(str(path))
        opens = sorted(tensors_np) == sorted(tensors_pt) and all(
            np.array_equal(tensors_np[k], tensors_pt[k].numpy()) for k in tensors_np)
        model = ftql.load(path)
        sb3 = model.to_sb3()
        obs = observations(model, model.gym_id, 1000, seed=7)
        sb3_actions, _ = sb3.predict(obs, deterministic=True)
        ftql_actions, _ = model.predict(obs)
        agree = int((sb3_actions == ftql_actions).sum())
        with torch.no_grad():
            q_sb3 = sb3.q_net(torch.as_tensor(obs)).numpy()
        dq = float(np.abs(q_sb3 - model.q_values(obs)).max())
        mean, std = evaluate_policy(sb3, gym.make(model.gym_id), n_eval_episodes=100, deterministic=True)
        ok &= same_eval and opens and agree == 1000
        rows.append(dict(model=path.name, architecture=model.architecture, train_wall_s=f"{wall:.1f}",
                         eval_same=int(same_eval), safetensors_open=int(opens), observations=len(obs),
                         actions_agree=agree, max_abs_q_diff=f"{dq:.6e}", sb3_mean_return=f"{mean:.4f}",
                         sb3_std_return=f"{std:.4f}"))
        print(f"| `{path.name}` ({model.architecture}) | {wall:.0f} s; {eval_lines(train)[0].strip()} | "
              f"{'yes' if same_eval else 'NO'} | {'yes' if opens else 'NO'} | {agree} of 1000 | {dq:.2e} | "
              f"{mean:.1f} ± {std:.1f} |")
    print(f"\nall checks {'hold' if ok else 'FAIL'}")
    import csv
    tmp = a.out / "sb3-check.csv.tmp"
    with open(tmp, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    tmp.replace(a.out / "sb3-check.csv")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
