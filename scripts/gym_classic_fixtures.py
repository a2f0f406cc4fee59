#!/usr/bin/env python3
"""Gymnasium trajectories of CartPole-v1 and Acrobot-v1, the fixtures of ftql's scalar environments.

Writes `tests/data/cartpole-v1-gymnasium.csv` and `tests/data/acrobot-v1-gymnasium.csv`: one row per
reset and per step, every float as Python's `repr` (shortest round-trip), so the Rust tests compare
bit for bit. Columns:

    traj,policy,step,action,<state...>,<obs...>,reward,terminated,truncated

Step 0 is the reset: the state Gymnasium drew (`env.unwrapped.state`) and the observation `reset`
returned. Every trajectory runs under `gymnasium.make` (so `TimeLimit` at 500 steps) until
`terminated or truncated`. Policies, chosen so that both ways of ending are covered:

* `random`: uniform actions from a numpy Generator of its own (mostly falls over / times out);
* `balance` (CartPole): push toward the pole's lean, `1 if theta + 0.5 theta_dot > 0 else 0`, which
  usually survives the 500 steps (truncation);
* `pump` (Acrobot): torque along the second joint's velocity, which swings up and terminates;
* `wide` (both): a reset followed by `env.unwrapped.state = ...` with a state drawn from a wider box
  (large velocities, angles near +-pi), so that Acrobot's `wrap` and `bound` and CartPole's
  thresholds are exercised; its step 0 row holds that state and its float32 observation.

Run: `python3 scripts/gym_classic_fixtures.py` (needs gymnasium and numpy; made with the versions
printed in the header comment of each file).
"""

import sys
from pathlib import Path

import gymnasium as gym
import numpy as np

OUT = Path(__file__).resolve().parent.parent / "tests" / "data"


def fmt(x):
    return repr(float(x))


def run(env_id, state_names, obs_names, policies, per_policy, seed0):
    env = gym.make(env_id)
    rows = []
    traj = 0
    for policy in policies:
        for k in range(per_policy):
            seed = seed0 + traj
            obs, _ = env.reset(seed=seed)
            pick = np.random.default_rng(10_000 + seed)
            u = env.unwrapped
            if policy == "wide":
                if env_id.startswith("CartPole"):
                    s = pick.uniform([-2.0, -2.5, -0.19, -3.0], [2.0, 2.5, 0.19, 3.0])
                    u.state = s.astype(np.float64)
                    obs = np.array(u.state, dtype=np.float32)
                else:
                    s = pick.uniform(
                        [-np.pi, -np.pi, -4 * np.pi, -9 * np.pi],
                        [np.pi, np.pi, 4 * np.pi, 9 * np.pi],
                    )
                    u.state = s.astype(np.float64)
                    obs = u._get_ob()
            state = np.asarray(u.state)
            rows.append([traj, policy, 0, ""] + [fmt(v) for v in state]
                        + [fmt(v) for v in obs] + ["", "", ""])
            step = 0
            while True:
                st = np.asarray(u.state, dtype=np.float64)
                if policy in ("random", "wide"):
                    a = int(pick.integers(env.action_space.n))
                elif policy == "balance":
                    a = 1 if st[2] + 0.5 * st[3] > 0 else 0
                elif policy == "pump":
                    a = 2 if st[3] > 0 else 0
                else:
                    raise ValueError(policy)
                obs, reward, terminated, truncated, _ = env.step(a)
                step += 1
                rows.append([traj, policy, step, a] + [fmt(v) for v in np.asarray(u.state)]
                            + [fmt(v) for v in obs]
                            + [fmt(reward), int(terminated), int(truncated)])
                if terminated or truncated:
                    break
            traj += 1
    header = (["traj", "policy", "step", "action"] + state_names
              + ["obs_" + n for n in obs_names] + ["reward", "terminated", "truncated"])
    return header, rows


def write(name, header, rows):
    OUT.mkdir(parents=True, exist_ok=True)
    path = OUT / name
    with open(path, "w") as f:
        f.write(f"# made by scripts/gym_classic_fixtures.py with gymnasium {gym.__version__}, "
                f"numpy {np.__version__}, python {sys.version.split()[0]}\n")
        f.write(",".join(header) + "\n")
        for r in rows:
            f.write(",".join(str(c) for c in r) + "\n")
    ends = {}
    for r in rows:
        if r[2] != 0 and (r[-2] == 1 or r[-1] == 1):
            key = "terminated" if r[-2] == 1 else "truncated"
            ends[key] = ends.get(key, 0) + 1
    print(f"{path}: {len(rows)} rows, ends {ends}")


def main():
    cp_state = ["x", "x_dot", "theta", "theta_dot"]
    h, rows = run("CartPole-v1", cp_state, cp_state, ["random", "balance", "wide"], 8, 0)
    write("cartpole-v1-gymnasium.csv", h, rows)
    ac_state = ["theta1", "theta2", "dtheta1", "dtheta2"]
    ac_obs = ["cos_theta1", "sin_theta1", "cos_theta2", "sin_theta2", "dtheta1", "dtheta2"]
    h, rows = run("Acrobot-v1", ac_state, ac_obs, ["random", "pump", "wide"], 6, 100)
    write("acrobot-v1-gymnasium.csv", h, rows)


if __name__ == "__main__":
    main()
