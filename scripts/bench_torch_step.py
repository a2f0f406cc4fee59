#!/usr/bin/env python3
"""PyTorch's time for the DQN training step ftql's kernel is measured against (results/dqn/).

    python3 scripts/bench_torch_step.py [--steps 300] [--reps 5] [--rainbow]

The same work as `ftql bench --deep`'s "training step": the zoo's network (2 -> 256 -> 256 -> 3,
ReLU), batch 128, one gradient step of SB3's DQN.train: target forward (no grad), online forward,
gather, smooth_l1_loss, backward, clip_grad_norm_(10), Adam (lr 4e-3, eps 1e-8). One thread
(torch.set_num_threads(1)), CPU. Prints steps/s per repetition and the median, as JSON.
Needs torch and numpy (e.g. a virtual environment with `pip install torch numpy`).

With --rainbow, the work of `ftql bench --deep`'s "Rainbow training step" instead: the trunk
2 -> 256 -> 256, a dueling C51 head of noisy layers (value 256 -> 51, advantage 256 -> 3 x 51,
factorised Gaussian noise resampled for the online and the target network every step, Kaixhin's
NoisyLinear), double action selection, CleanRL's projection on [-50, 0] with per-sample n-step
discounts, the cross-entropy weighted by importance weights, backward, clipping, Adam. The batch
indices are uniform and the weights given (ftql also samples its sum tree and updates priorities,
which is a small share of its step).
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
    ap.add_argument("--rainbow", action="store_true")
    args = ap.parse_args()
    torch.set_num_threads(1)
    if args.rainbow:
        return rainbow(args)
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


class NoisyLinear(nn.Module):
    def __init__(self, inp, out, sigma0=0.5):
        super().__init__()
        r = 1 / inp ** 0.5
        self.w_mu = nn.Parameter(torch.empty(out, inp).uniform_(-r, r))
        self.w_sigma = nn.Parameter(torch.full((out, inp), sigma0 * r))
        self.b_mu = nn.Parameter(torch.empty(out).uniform_(-r, r))
        self.b_sigma = nn.Parameter(torch.full((out,), sigma0 * r))
        self.register_buffer("w_eps", torch.zeros(out, inp))
        self.register_buffer("b_eps", torch.zeros(out))
        self.inp, self.out = inp, out

    def reset_noise(self):
        f = lambda x: x.sign().mul_(x.abs().sqrt_())
        e_in, e_out = f(torch.randn(self.inp)), f(torch.randn(self.out))
        self.w_eps.copy_(e_out.outer(e_in))
        self.b_eps.copy_(e_out)

    def forward(self, x):
        return F.linear(x, self.w_mu + self.w_sigma * self.w_eps, self.b_mu + self.b_sigma * self.b_eps)


class RainbowNet(nn.Module):
    def __init__(self, atoms=51):
        super().__init__()
        self.trunk = nn.Sequential(nn.Linear(2, 256), nn.ReLU(), nn.Linear(256, 256), nn.ReLU())
        self.value, self.adv, self.atoms = NoisyLinear(256, atoms), NoisyLinear(256, 3 * atoms), atoms

    def reset_noise(self):
        self.value.reset_noise()
        self.adv.reset_noise()

    def forward(self, x):
        h = self.trunk(x)
        v = self.value(h).view(-1, 1, self.atoms)
        a = self.adv(h).view(-1, 3, self.atoms)
        return v + a - a.mean(dim=1, keepdim=True)


def rainbow(args):
    torch.manual_seed(0)
    atoms, v_min, v_max, batch = 51, -50.0, 0.0, 128
    online, target = RainbowNet(atoms), RainbowNet(atoms)
    target.load_state_dict(online.state_dict())
    opt = torch.optim.Adam(online.parameters(), lr=4e-3, eps=1e-8)
    z = torch.linspace(v_min, v_max, atoms)
    delta_z = (v_max - v_min) / (atoms - 1)
    n = 10_000
    obs = torch.rand(n, 2) * torch.tensor([1.8, 0.14]) - torch.tensor([1.2, 0.07])
    next_obs = torch.rand(n, 2) * torch.tensor([1.8, 0.14]) - torch.tensor([1.2, 0.07])
    actions = torch.randint(0, 3, (n,))
    rewards = -torch.ones(n) * 2.9404
    dones = (torch.rand(n) < 0.01).float()
    discounts = torch.full((n,), 0.98 ** 3)
    weights = torch.rand(n) * 0.5 + 0.5
    rows = torch.arange(batch)

    def step():
        idx = torch.randint(0, n, (batch,))
        online.reset_noise()
        target.reset_noise()
        r, d, g = rewards[idx].unsqueeze(1), dones[idx].unsqueeze(1), discounts[idx].unsqueeze(1)
        with torch.no_grad():
            best = (torch.softmax(online(next_obs[idx]), dim=2) * z).sum(2).argmax(1)
            next_pmf = torch.softmax(target(next_obs[idx]), dim=2)[rows, best]
            tz = (r + g * z * (1 - d)).clamp(v_min, v_max)
            b = (tz - v_min) / delta_z
            lo, up = b.floor().clamp(0, atoms - 1), b.ceil().clamp(0, atoms - 1)
            d_m_l = (up + (lo == up).float() - b) * next_pmf
            d_m_u = (b - lo) * next_pmf
            proj = torch.zeros_like(next_pmf)
            proj.scatter_add_(1, lo.long(), d_m_l)
            proj.scatter_add_(1, up.long(), d_m_u)
        logits = online(obs[idx])[rows, actions[idx]]
        ce = -(proj * torch.log_softmax(logits, dim=1)).sum(1)
        loss = (weights[idx] * ce).mean()
        opt.zero_grad()
        loss.backward()
        torch.nn.utils.clip_grad_norm_(online.parameters(), 10.0)
        opt.step()
        return ce.detach()

    for _ in range(30):
        step()
    rates = []
    for _ in range(args.reps):
        t = time.perf_counter()
        for _ in range(args.steps):
            step()
        rates.append(args.steps / (time.perf_counter() - t))
    print(json.dumps({"torch": torch.__version__, "threads": torch.get_num_threads(), "work": "rainbow",
                      "steps_per_sec": rates, "median": statistics.median(rates)}))


if __name__ == "__main__":
    main()
