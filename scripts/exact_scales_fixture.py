#!/usr/bin/env python3
"""The exact optimum at reward scales and discounts the studies never used, computed from
Gymnasium's own `env.P` by numpy without value iteration: the fixture of tests/toy_text.rs's
`the_exact_optimum_at_every_scale` (docs#exact-values).

Writes `tests/data/exact-scales.json`, one case per FrozenLake task, `reward_schedule` (goal, hole,
frozen) and gamma:

* `v_star`: V* per state by policy iteration, each policy evaluated exactly by a linear solve
  (`numpy.linalg.solve` of `(I - gamma P_pi) v = r_pi`, the terminating outcomes contributing no
  continuation), improved until the policy is stable;
* `v_horizon`: V per state of the task cut at `horizon` steps (backward induction, `V_0 = 0`);
* `best_return`: the largest undiscounted return within `max_steps` steps from the start, over
  policies and outcomes (backward induction on `max r + U(s')`).

Run: `python3 scripts/exact_scales_fixture.py` (needs gymnasium and numpy; their versions are
written into the file).
"""

import json
from pathlib import Path

import gymnasium as gym
import numpy as np

OUT = Path(__file__).resolve().parent.parent / "tests" / "data" / "exact-scales.json"

# (Gymnasium id, reward_schedule as (goal, hole, frozen), gamma, horizon)
CASES = [
    ("FrozenLake-v1", (1e-10, 0.0, 0.0), 0.9, 100),
    ("FrozenLake-v1", (1e-10, 0.0, 0.0), 0.99, 100),
    ("FrozenLake-v1", (1.0, 0.0, 0.0), 0.99, 100),
    ("FrozenLake-v1", (1e8, 0.0, 0.0), 0.99, 100),
    ("FrozenLake-v1", (1.0, 0.0, 0.1), 0.9, 100),
    ("FrozenLake8x8-v1", (1e-10, 0.0, 0.0), 0.99, 200),
    ("FrozenLake8x8-v1", (1e8, 0.0, 0.0), 0.99, 200),
]


def model(env_id, schedule):
    env = gym.make(env_id, reward_schedule=schedule).unwrapped
    ns, na = env.observation_space.n, env.action_space.n
    return env.P, ns, na, np.asarray(env.initial_state_distrib, dtype=float), env


def evaluate(P, ns, pi, gamma):
    a = np.eye(ns)
    r = np.zeros(ns)
    for s in range(ns):
        for p, nxt, rew, term in P[s][pi[s]]:
            r[s] += p * rew
            if not term:
                a[s, nxt] -= gamma * p
    return np.linalg.solve(a, r)


def q_of(P, ns, na, v, gamma):
    q = np.zeros((ns, na))
    for s in range(ns):
        for a in range(na):
            q[s, a] = sum(p * (rew + gamma * v[nxt] * (1 - term)) for p, nxt, rew, term in P[s][a])
    return q


def policy_iteration(P, ns, na, gamma):
    pi = np.zeros(ns, dtype=int)
    while True:
        v = evaluate(P, ns, pi, gamma)
        q = q_of(P, ns, na, v, gamma)
        best = q.max(1)
        # Keep the current action unless another is better by more than rounding.
        better = best > q[np.arange(ns), pi] + 1e-12 * abs(best).max()
        if not better.any():
            return v
        pi = np.where(better, q.argmax(1), pi)


def horizon_values(P, ns, na, gamma, horizon):
    v = np.zeros(ns)
    for _ in range(horizon):
        v = q_of(P, ns, na, v, gamma).max(1)
    return v


def best_return(P, ns, na, start, steps):
    u = np.zeros(ns)
    for _ in range(steps):
        u = np.array([max(rew + (0.0 if term else u[nxt])
                          for a in range(na) for p, nxt, rew, term in P[s][a] if p > 0)
                      for s in range(ns)])
    return float(max(u[s] for s in range(ns) if start[s] > 0))


def main():
    cases = []
    for env_id, schedule, gamma, horizon in CASES:
        P, ns, na, start, env = model(env_id, schedule)
        max_steps = gym.spec(env_id).max_episode_steps
        cases.append({
            "env": env_id, "reward_goal": schedule[0], "reward_hole": schedule[1],
            "reward_frozen": schedule[2], "gamma": gamma, "horizon": horizon,
            "max_steps": max_steps,
            "v_star": policy_iteration(P, ns, na, gamma).tolist(),
            "v_horizon": horizon_values(P, ns, na, gamma, horizon).tolist(),
            "best_return": best_return(P, ns, na, start, max_steps),
        })
    OUT.write_text(json.dumps({"gymnasium": gym.__version__, "numpy": np.__version__,
                               "cases": cases}, indent=1) + "\n")
    print(f"wrote {len(cases)} cases to {OUT}")


if __name__ == "__main__":
    main()
