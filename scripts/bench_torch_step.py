#!/usr/bin/env python3
"""PyTorch's time for the DQN training step ftql's kernel is measured against (results/dqn/).

    python3 scripts/bench_torch_step.py [--steps 300] [--reps 5]

The same work as `ftql bench --deep`'s "training step": the zoo's network (2 -> 256 -> 256 -> 3,
ReLU), batch 128, one gradient step of SB3's DQN.train: target forward (no grad), online forward,
gather, smooth_l1_loss, backward, clip_grad_norm_(10), Adam (lr 4e-3, eps 1e-8). One thread
(torch.set_num_threads(1)), CPU. Prints steps/s per repetition and the median, as JSON.
Needs torch and numpy (e.g. a virtual environment with `pip install torch numpy`).
"""

import argparse
import json
import statistics
import time

import torch
import torch.nn as nn
import torch.nn.functional as F


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--reps", type=int, default=5)
    args = ap.parse_args()
    torch.set_num_threads(1)
    torch.manual_seed(0)
    make = lambda: nn.Sequential(nn.Linear(2, 256), nn.ReLU(), nn.Linear(256, 256), nn.ReLU(), nn.Linear(256, 3))
    online, target = make(), make()
    target.load_state_dict(online.state_dict())
    opt = torch.optim.Adam(online.parameters(), lr=4e-3, eps=1e-8)
    n = 10_000
    obs = torch.rand(n, 2) * torch.tensor([1.8, 0.14]) - torch.tensor([1.2, 0.07])
    next_obs = torch.rand(n, 2) * torch.tensor([1.8, 0.14]) - torch.tensor([1.2, 0.07])
    actions = torch.randint(0, 3, (n, 1))
    rewards = -torch.ones(n, 1)
    dones = (torch.rand(n, 1) < 0.01).float()

    def step():
        idx = torch.randint(0, n, (128,))
        with torch.no_grad():
            nq, _ = target(next_obs[idx]).max(dim=1)
            y = rewards[idx] + (1 - dones[idx]) * 0.98 * nq.reshape(-1, 1)
        q = torch.gather(online(obs[idx]), 1, actions[idx])
        loss = F.smooth_l1_loss(q, y)
        opt.zero_grad()
        loss.backward()
        torch.nn.utils.clip_grad_norm_(online.parameters(), 10.0)
        opt.step()

    for _ in range(50):
        step()
    rates = []
    for _ in range(args.reps):
        t = time.perf_counter()
        for _ in range(args.steps):
            step()
        rates.append(args.steps / (time.perf_counter() - t))
    print(json.dumps({"torch": torch.__version__, "threads": torch.get_num_threads(),
                      "steps_per_sec": rates, "median": statistics.median(rates)}))


if __name__ == "__main__":
    main()
