"""PyTorch-computed fixtures of the C51 projection (CleanRL's c51.py, line by line) and of the
cross-entropy loss and its gradient, for tests/deep.rs (run once; committed).

Usage: python scripts/torch_c51_fixtures.py   (needs torch)
"""
import json
import pathlib

import torch

torch.manual_seed(0)
cases = []
for v_min, v_max, n_atoms in [(-100.0, 0.0, 51), (-60.0, 10.0, 21), (-10.0, 10.0, 11)]:
    atoms = torch.linspace(v_min, v_max, steps=n_atoms)
    batch = 6
    next_pmfs = torch.softmax(torch.randn(batch, n_atoms) * 2, dim=1)
    rewards = torch.tensor([-1.0, -1.0, -3.5, 0.0, -200.0, 5.0])
    dones = torch.tensor([0.0, 1.0, 0.0, 0.0, 1.0, 0.0])
    gamma = 0.99 ** 3
    delta_z = (v_max - v_min) / (n_atoms - 1)
    next_atoms = rewards.unsqueeze(1) + gamma * atoms * (1 - dones.unsqueeze(1))
    tz = next_atoms.clamp(v_min, v_max)
    b = (tz - v_min) / delta_z
    l = b.floor().clamp(0, n_atoms - 1)
    u = b.ceil().clamp(0, n_atoms - 1)
    d_m_l = (u + (l == u).float() - b) * next_pmfs
    d_m_u = (b - l) * next_pmfs
    target = torch.zeros_like(next_pmfs)
    for i in range(batch):
        target[i].index_add_(0, l[i].long(), d_m_l[i])
        target[i].index_add_(0, u[i].long(), d_m_u[i])
    logits = (torch.randn(batch, n_atoms) * 3).requires_grad_(True)
    loss = -(target * torch.log_softmax(logits, dim=1)).sum(dim=1)
    loss.sum().backward()
    cases.append({
        "v_min": v_min, "v_max": v_max, "atoms": n_atoms, "gamma_n": gamma,
        "z": atoms.tolist(), "next_pmf": next_pmfs.tolist(), "reward": rewards.tolist(),
        "done": dones.tolist(), "target": target.tolist(), "logits": logits.detach().tolist(),
        "loss": loss.detach().tolist(), "grad": logits.grad.tolist(),
    })
out = pathlib.Path(__file__).resolve().parent.parent / "tests" / "data" / "torch_c51.json"
out.write_text(json.dumps({"torch": torch.__version__, "cases": cases}))
print("torch", torch.__version__, "wrote", len(cases), "cases to", out)
