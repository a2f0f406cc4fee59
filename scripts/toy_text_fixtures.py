#!/usr/bin/env python3
"""Gymnasium's toy-text tasks, the fixtures of ftql's discrete environments (docs#toy-text).

Writes into `tests/data/`:

* `toy-text-gymnasium.csv`: trajectories under `gymnasium.make(id, **kwargs)` (so with its
  `TimeLimit`), one row per reset and per step:

      variant,seed,step,action,state,reward,terminated,truncated,prob,action_mask

  Step 0 is `reset(seed=seed)`; the actions are uniform from a numpy Generator of their own
  (`default_rng(10_000 + seed)`), so holes, the cliff, illegal pick-ups and the time limits all
  occur; each trajectory runs until `terminated or truncated` or 300 steps. Floats are Python's
  `repr` (shortest round-trip). `action_mask` is Taxi's `info["action_mask"]` as digits.
  Taxi's fickle variants (`FICKLE`) pick the passenger up whenever that is legal.
* `toy-text-P.csv`: every variant's `env.unwrapped.P`, one row per outcome:
  `variant,state,action,index,prob,next,reward,terminated`.
* `toy-text-qstar-<variant>-<gamma>.npy`: Q* by value iteration on `env.P` in numpy (float64,
  states x actions), for gamma 0.9 and 0.99, iterated until the largest change is below 1e-13:
  `Q[s, a] = sum p * (r + gamma * V[s'] * (1 - terminated))`, `V = Q.max(1)`.

Run: `python3 scripts/toy_text_fixtures.py` (needs gymnasium and numpy; the versions are printed
in the CSVs' header comment).
"""

from pathlib import Path

import gymnasium as gym
import numpy as np

OUT = Path(__file__).resolve().parent.parent / "tests" / "data"

# (variant name, Gymnasium id, keyword arguments)
VARIANTS = [
    ("frozenlake", "FrozenLake-v1", {}),
    ("frozenlake-dry", "FrozenLake-v1", {"is_slippery": False}),
    ("frozenlake-custom", "FrozenLake-v1",
     {"success_rate": 0.75, "reward_schedule": (2, -1, -0.01)}),
    ("frozenlake8x8", "FrozenLake8x8-v1", {}),
    ("frozenlake8x8-dry", "FrozenLake8x8-v1", {"is_slippery": False}),
    ("cliffwalking", "CliffWalking-v1", {}),
    ("cliffwalkingslippery", "CliffWalkingSlippery-v1", {}),
    ("taxi", "Taxi-v4", {}),
    ("taxi-rainy", "Taxi-v4", {"is_rainy": True}),
    ("taxi-rainy-06", "Taxi-v4", {"is_rainy": True, "rainy_probability": 0.6}),
]
# Taxi's fickle passenger: trajectories only (env.P does not describe the fickleness). Their
# actions pick the passenger up whenever that is legal, so that the changes occur.
FICKLE = [
    ("taxi-fickle", "Taxi-v4", {"fickle_passenger": True}),
    ("taxi-fickle-1", "Taxi-v4", {"fickle_passenger": True, "fickle_probability": 1.0}),
    ("taxi-fickle-rainy", "Taxi-v4", {"fickle_passenger": True, "is_rainy": True,
                                      "fickle_probability": 0.7}),
]
SEEDS = range(12)
MAX_ROWS = 300
GAMMAS = [0.9, 0.99]


def fmt(x):
    return repr(float(x))


def mask(info):
    m = info.get("action_mask")
    return "" if m is None else "".join(str(int(v)) for v in m)


def trajectories(out):
    for name, env_id, kwargs in VARIANTS + FICKLE:
        env = gym.make(env_id, **kwargs)
        n = env.action_space.n
        fickle = kwargs.get("fickle_passenger", False)
        for seed in SEEDS:
            acts = np.random.default_rng(10_000 + seed)
            s, info = env.reset(seed=seed)
            out.append(f"{name},{seed},0,,{s},,,,{fmt(info['prob'])},{mask(info)}")
            for t in range(1, MAX_ROWS + 1):
                a = int(acts.integers(n))
                if fickle and info["action_mask"][4]:
                    a = 4
                s, r, term, trunc, info = env.step(a)
                out.append(f"{name},{seed},{t},{a},{s},{fmt(r)},{int(term)},{int(trunc)},"
                           f"{fmt(info['prob'])},{mask(info)}")
                if term or trunc:
                    break


def model(env):
    P = env.unwrapped.P
    return P, len(P), len(P[0])


def value_iteration(P, ns, na, gamma):
    q = np.zeros((ns, na))
    while True:
        v = q.max(axis=1)
        new = np.zeros_like(q)
        for s in range(ns):
            for a in range(na):
                new[s, a] = sum(p * (r + gamma * v[s2] * (1.0 - float(t)))
                                for p, s2, r, t in P[s][a])
        if np.abs(new - q).max() < 1e-13:
            return new
        q = new


def main():
    header = f"# gymnasium {gym.__version__}, numpy {np.__version__}: scripts/toy_text_fixtures.py"
    rows = [header, "variant,seed,step,action,state,reward,terminated,truncated,prob,action_mask"]
    trajectories(rows)
    (OUT / "toy-text-gymnasium.csv").write_text("\n".join(rows) + "\n")
    prows = [header, "variant,state,action,index,prob,next,reward,terminated"]
    for name, env_id, kwargs in VARIANTS:
        P, ns, na = model(gym.make(env_id, **kwargs))
        for s in range(ns):
            for a in range(na):
                for i, (p, s2, r, t) in enumerate(P[s][a]):
                    prows.append(f"{name},{s},{a},{i},{fmt(p)},{int(s2)},{fmt(r)},{int(t)}")
        if name in ("frozenlake", "frozenlake8x8", "cliffwalking", "cliffwalkingslippery",
                    "taxi", "taxi-rainy"):
            for g in GAMMAS:
                np.save(OUT / f"toy-text-qstar-{name}-{g}.npy", value_iteration(P, ns, na, g))
    (OUT / "toy-text-P.csv").write_text("\n".join(prows) + "\n")


if __name__ == "__main__":
    main()
