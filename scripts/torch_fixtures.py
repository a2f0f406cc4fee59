#!/usr/bin/env python3
"""Computes, with PyTorch, the numbers the network tests of ftql check against.

    python3 scripts/torch_fixtures.py > tests/data/torch_nn.json

Needs torch and numpy (a virtual environment is enough: `pip install torch numpy`; it runs on the CPU).
The tests themselves do not need PyTorch: they read the JSON this writes.

For fixed weights and inputs (drawn here with numpy's default_rng, seeds below, and stored in the
file), it records:
  * forward outputs of a plain and a dueling MLP (ReLU), the Huber loss (`smooth_l1_loss`, beta 1)
    of the outputs at chosen actions against targets, every parameter's gradient, the gradients after
    `clip_grad_norm_`, and the parameters after three Adam steps (each step recomputes loss and
    gradients at the new parameters, clipping included);
  * one DQN training step with Stable-Baselines3's arithmetic (`dqn.py`'s `train`): the target
    `r + (1 - done) * gamma * max_a Q_target(s', a)` (plain) or `Q_target(s', argmax_a Q(s', a))`
    (double), the loss, the clipped gradients and the parameters after one Adam step.
Weights are written in PyTorch's layout: `weight` is `[out][in]`.
"""

import json
import sys

import numpy as np
import torch
import torch.nn as nn
import torch.nn.functional as F

torch.set_num_threads(1)
torch.use_deterministic_algorithms(True)


class QNet(nn.Module):
    def __init__(self, inp, hidden, outputs, dueling):
        super().__init__()
        layers, prev = [], inp
        for h in hidden:
            layers += [nn.Linear(prev, h), nn.ReLU()]
            prev = h
        self.trunk = nn.Sequential(*layers)
        self.dueling = dueling
        if dueling:
            self.value = nn.Linear(prev, 1)
        self.head = nn.Linear(prev, outputs)

    def linears(self):
        out = [m for m in self.trunk if isinstance(m, nn.Linear)]
        if self.dueling:
            out.append(self.value)
        out.append(self.head)
        return out

    def forward(self, x):
        h = self.trunk(x)
        if self.dueling:
            a = self.head(h)
            return self.value(h) + a - a.mean(dim=1, keepdim=True)
        return self.head(h)


def set_weights(net, rng, scale=0.7):
    with torch.no_grad():
        for lin in net.linears():
            lin.weight.copy_(torch.from_numpy(rng.uniform(-scale, scale, lin.weight.shape).astype(np.float32)))
            lin.bias.copy_(torch.from_numpy(rng.uniform(-scale, scale, lin.bias.shape).astype(np.float32)))


def dump_weights(net):
    return [{"weight": lin.weight.detach().tolist(), "bias": lin.bias.detach().tolist()} for lin in net.linears()]


def grads(net):
    return [{"weight": lin.weight.grad.detach().tolist(), "bias": lin.bias.grad.detach().tolist()} for lin in net.linears()]


def f32(a):
    return torch.from_numpy(np.asarray(a, dtype=np.float32))


def net_case(name, dueling, seed):
    rng = np.random.default_rng(seed)
    hidden, batch = [5, 4], 6
    net = QNet(2, hidden, 3, dueling)
    set_weights(net, rng)
    x = rng.uniform(-1.5, 1.5, (batch, 2)).astype(np.float32)
    actions = rng.integers(0, 3, batch)
    targets = rng.uniform(-3.0, 3.0, batch).astype(np.float32)
    case = {"name": name, "dueling": dueling, "input": 2, "hidden": hidden, "outputs": 3,
            "weights": dump_weights(net), "x": x.tolist(), "actions": actions.tolist(),
            "targets": targets.tolist(), "max_norm": 0.5, "lr": 0.01, "eps": 1e-8}
    opt = torch.optim.Adam(net.parameters(), lr=case["lr"], eps=case["eps"], foreach=False)
    xt, at, yt = f32(x), torch.from_numpy(actions).long().reshape(-1, 1), f32(targets).reshape(-1, 1)
    steps = []
    for step in range(3):
        q = net(xt)
        loss = F.smooth_l1_loss(torch.gather(q, 1, at), yt)
        opt.zero_grad()
        loss.backward()
        record = {"q": q.detach().tolist(), "loss": loss.item(), "grads": grads(net)}
        norm = torch.nn.utils.clip_grad_norm_(net.parameters(), case["max_norm"])
        record["grad_norm"] = norm.item()
        record["clipped"] = grads(net)
        opt.step()
        record["after"] = dump_weights(net)
        steps.append(record)
    case["steps"] = steps
    return case


def dqn_case(name, double, dueling, seed):
    rng = np.random.default_rng(seed)
    hidden, batch, gamma = [6, 5], 8, 0.98
    online, target = QNet(2, hidden, 3, dueling), QNet(2, hidden, 3, dueling)
    set_weights(online, rng)
    set_weights(target, rng)
    obs = rng.uniform(-1.2, 0.6, (batch, 2)).astype(np.float32)
    next_obs = rng.uniform(-1.2, 0.6, (batch, 2)).astype(np.float32)
    actions = rng.integers(0, 3, batch)
    rewards = rng.choice([-1.0, 0.5], batch).astype(np.float32)
    dones = np.zeros(batch, dtype=np.float32)
    dones[2] = 1.0
    opt = torch.optim.Adam(online.parameters(), lr=4e-3, eps=1e-8, foreach=False)
    r, d = f32(rewards).reshape(-1, 1), f32(dones).reshape(-1, 1)
    with torch.no_grad():
        next_q = target(f32(next_obs))
        if double:
            best = online(f32(next_obs)).argmax(dim=1, keepdim=True)
            next_q = torch.gather(next_q, 1, best)
        else:
            next_q, _ = next_q.max(dim=1)
            next_q = next_q.reshape(-1, 1)
        y = r + (1 - d) * gamma * next_q
    current = torch.gather(online(f32(obs)), 1, torch.from_numpy(actions).long().reshape(-1, 1))
    loss = F.smooth_l1_loss(current, y)
    opt.zero_grad()
    loss.backward()
    norm = torch.nn.utils.clip_grad_norm_(online.parameters(), 10.0)
    clipped = grads(online)
    opt.step()
    return {"name": name, "double": double, "dueling": dueling, "input": 2, "hidden": hidden, "outputs": 3,
            "gamma": gamma, "lr": 4e-3, "eps": 1e-8, "max_norm": 10.0,
            "online": None, "target": dump_weights(target), "obs": obs.tolist(), "next_obs": next_obs.tolist(),
            "actions": actions.tolist(), "rewards": rewards.tolist(), "dones": dones.tolist(),
            "y": y.reshape(-1).tolist(), "loss": loss.item(), "grad_norm": norm.item(), "clipped": clipped,
            "after": dump_weights(online), "online_before": None}


def dqn_case_with_before(name, double, dueling, seed):
    # Record the online weights before the step by re-drawing them with the same seed.
    rng = np.random.default_rng(seed)
    net = QNet(2, [6, 5], 3, dueling)
    set_weights(net, rng)
    case = dqn_case(name, double, dueling, seed)
    case["online"] = dump_weights(net)
    del case["online_before"]
    return case


def main():
    out = {
        "torch": torch.__version__,
        "nets": [net_case("plain", False, 1), net_case("dueling", True, 2)],
        "dqn": [dqn_case_with_before("dqn", False, False, 3), dqn_case_with_before("double", True, False, 4),
                dqn_case_with_before("double-dueling", True, True, 5)],
    }
    json.dump(out, sys.stdout, indent=1)
    sys.stdout.write("\n")


if __name__ == "__main__":
    main()
