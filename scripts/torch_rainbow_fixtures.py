"""PyTorch-computed fixtures of one Rainbow-style gradient step (without noise: noisy layers have
their own fixtures, scripts/torch_noisy_fixtures.py), for tests/rainbow.rs (run once; committed).

Each case is a C51 head (CleanRL's c51.py arithmetic) with or without double and dueling, or a
scalar head with importance weights, on a batch with per-sample n-step discounts gamma^k and
importance weights w (prioritized replay):

  C51:    a* = argmax_a mean(pmf_net(s')[a]), net = online (double) or target;
          target = project(r, discount * (1 - done), pmf_target(s')[a*]);
          ce_i = -sum target log_softmax(online(s)[a_i]); loss = mean(w_i ce_i)
  scalar: y = r + (1 - done) discount max/argmax Q; loss = mean(w_i smooth_l1(Q(s,a_i), y_i))

then clip_grad_norm_(10) and one Adam step (lr 4e-3, eps 1e-8). Layers are listed in ftql's
layout order (trunk, then value and advantage, or the one output layer), weights [out][in].

Usage: python scripts/torch_rainbow_fixtures.py   (needs torch, numpy)
"""
import json
import pathlib

import numpy as np
import torch
import torch.nn as nn
import torch.nn.functional as F

torch.set_num_threads(1)
torch.use_deterministic_algorithms(True)


class Net(nn.Module):
    def __init__(self, hidden, actions, atoms, dueling):
        super().__init__()
        layers, prev = [], 2
        for h in hidden:
            layers += [nn.Linear(prev, h), nn.ReLU()]
            prev = h
        self.trunk = nn.Sequential(*layers)
        self.actions, self.atoms, self.dueling = actions, atoms, dueling
        if dueling:
            self.value = nn.Linear(prev, atoms)
        self.head = nn.Linear(prev, actions * atoms)

    def linears(self):
        out = [m for m in self.trunk if isinstance(m, nn.Linear)]
        if self.dueling:
            out.append(self.value)
        return out + [self.head]

    def forward(self, x):
        h = self.trunk(x)
        a = self.head(h).view(-1, self.actions, self.atoms)
        if self.dueling:
            v = self.value(h).view(-1, 1, self.atoms)
            a = v + a - a.mean(dim=1, keepdim=True)
        return a.reshape(-1, self.actions * self.atoms)


def set_weights(net, rng, scale=0.6):
    with torch.no_grad():
        for lin in net.linears():
            lin.weight.copy_(torch.from_numpy(rng.uniform(-scale, scale, lin.weight.shape).astype(np.float32)))
            lin.bias.copy_(torch.from_numpy(rng.uniform(-scale, scale, lin.bias.shape).astype(np.float32)))


def dump(net):
    return [{"weight": l.weight.detach().tolist(), "bias": l.bias.detach().tolist()} for l in net.linears()]


def case(name, seed, c51, double, dueling, atoms=11, v_min=-10.0, v_max=0.0):
    rng = np.random.default_rng(seed)
    hidden, batch, A = [6, 5], 8, 3
    Z = atoms if c51 else 1
    online, target = Net(hidden, A, Z, dueling), Net(hidden, A, Z, dueling)
    set_weights(online, rng)
    before = dump(online)
    set_weights(target, rng)
    obs = rng.uniform(-1.2, 0.6, (batch, 2)).astype(np.float32)
    next_obs = rng.uniform(-1.2, 0.6, (batch, 2)).astype(np.float32)
    actions = rng.integers(0, A, batch)
    rewards = rng.choice([-1.0, -1.98, -2.9404, 0.5], batch).astype(np.float32)
    dones = np.zeros(batch, dtype=np.float32)
    dones[2] = 1.0
    discounts = rng.choice([0.98, 0.98 ** 2, 0.98 ** 3], batch).astype(np.float32)
    weights = rng.uniform(0.2, 1.0, batch).astype(np.float32)
    weights[rng.integers(0, batch)] = 1.0
    t = lambda a: torch.from_numpy(np.asarray(a))
    r, d, g, w = t(rewards), t(dones), t(discounts), t(weights)
    at = t(actions).long()
    opt = torch.optim.Adam(online.parameters(), lr=4e-3, eps=1e-8, foreach=False)
    with torch.no_grad():
        if c51:
            z = torch.linspace(v_min, v_max, steps=atoms)
            pmf_t = torch.softmax(target(t(next_obs)).view(batch, A, Z), dim=2)
            pick = torch.softmax(online(t(next_obs)).view(batch, A, Z), dim=2) if double else pmf_t
            best = (pick * z).sum(2).argmax(1)
            next_pmf = pmf_t[torch.arange(batch), best]
            delta_z = (v_max - v_min) / (atoms - 1)
            next_atoms = r.unsqueeze(1) + g.unsqueeze(1) * z * (1 - d.unsqueeze(1))
            tz = next_atoms.clamp(v_min, v_max)
            b = (tz - v_min) / delta_z
            lo = b.floor().clamp(0, atoms - 1)
            up = b.ceil().clamp(0, atoms - 1)
            d_m_l = (up + (lo == up).float() - b) * next_pmf
            d_m_u = (b - lo) * next_pmf
            proj = torch.zeros_like(next_pmf)
            for i in range(batch):
                proj[i].index_add_(0, lo[i].long(), d_m_l[i])
                proj[i].index_add_(0, up[i].long(), d_m_u[i])
        else:
            q_t = target(t(next_obs))
            if double:
                best = online(t(next_obs)).argmax(1, keepdim=True)
                nq = torch.gather(q_t, 1, best).reshape(-1)
            else:
                nq = q_t.max(1).values
            y = r + ((1 - d) * g) * nq
    if c51:
        logits = online(t(obs)).view(batch, A, Z)[torch.arange(batch), at]
        per_sample = -(proj * torch.log_softmax(logits, dim=1)).sum(1)
        errors = per_sample
    else:
        q = torch.gather(online(t(obs)), 1, at.reshape(-1, 1)).reshape(-1)
        per_sample = F.smooth_l1_loss(q, y, reduction="none")
        errors = (y - q).abs()
    loss = (w * per_sample).mean()
    opt.zero_grad()
    loss.backward()
    norm = torch.nn.utils.clip_grad_norm_(online.parameters(), 10.0)
    opt.step()
    return {
        "name": name, "c51": c51, "double": double, "dueling": dueling, "hidden": hidden,
        "atoms": atoms, "v_min": v_min, "v_max": v_max, "gamma": 0.98,
        "online": before, "target": dump(target), "obs": obs.tolist(), "next_obs": next_obs.tolist(),
        "actions": actions.tolist(), "rewards": rewards.tolist(), "dones": dones.tolist(),
        "discounts": discounts.tolist(), "weights": weights.tolist(),
        "loss": loss.item(), "errors": errors.detach().tolist(), "grad_norm": norm.item(),
        "after": dump(online),
    }


cases = [
    case("c51", 1, True, False, False),
    case("c51 double dueling", 2, True, True, True),
    case("c51 dueling, wide support", 3, True, False, True, atoms=21, v_min=-50.0, v_max=0.0),
    case("scalar double dueling, weighted", 4, False, True, True),
]
out = pathlib.Path(__file__).resolve().parent.parent / "tests" / "data" / "torch_rainbow.json"
out.write_text(json.dumps({"torch": torch.__version__, "cases": cases}))
print("torch", torch.__version__, "wrote", len(cases), "cases to", out)
