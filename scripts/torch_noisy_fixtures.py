"""PyTorch-computed fixtures of noisy linear layers (Fortunato et al. 2018, factorised Gaussian,
the NoisyLinear of Kaixhin's Rainbow with docs#dqn's sigma0 / sqrt(fan_in) for both sigmas)
and of a dueling C51 head, forward and backward, for tests/deep.rs (run once; committed).

Each case is an MLP with ReLU; its layers are listed in ftql's layout order (trunk, then value and
advantage for a dueling head, or one output layer). For every layer: mu and sigma of weight
([out][in], PyTorch's order) and bias, and the raw normal draws eps_in, eps_out (noisy layers only;
f(x) = sgn(x) sqrt|x| is applied by both sides). The loss is sum(out * dy) for a fixed dy, so the
gradients are those of any loss with that output gradient.

Usage: python scripts/torch_noisy_fixtures.py   (needs torch)
"""
import json
import math
import pathlib

import torch

torch.manual_seed(0)


def f(x):
    return x.sign().mul(x.abs().sqrt())


def case(name, hidden, actions, atoms, dueling, noisy_all, batch=5, sigma0=0.5):
    widths = [2] + hidden
    shapes = [(widths[i], widths[i + 1]) for i in range(len(hidden))]
    top = widths[-1]
    if dueling:
        shapes += [(top, atoms), (top, actions * atoms)]
    else:
        shapes += [(top, actions * atoms)]
    layers = []
    for i, (inp, out) in enumerate(shapes):
        noisy = noisy_all or i >= len(hidden)
        bound = 1 / math.sqrt(inp)
        L = {
            "inp": inp, "out": out, "noisy": noisy,
            "w_mu": (torch.rand(out, inp) * 2 - 1) * bound,
            "b_mu": (torch.rand(out) * 2 - 1) * bound,
        }
        if noisy:
            # sigma perturbed away from its constant start so that a mix-up of blocks shows
            L["w_sigma"] = sigma0 / math.sqrt(inp) * (1 + 0.5 * torch.rand(out, inp))
            L["b_sigma"] = sigma0 / math.sqrt(inp) * (1 + 0.5 * torch.rand(out))
            L["eps_in"] = torch.randn(inp)
            L["eps_out"] = torch.randn(out)
        for k in ["w_mu", "b_mu", "w_sigma", "b_sigma"]:
            if k in L:
                L[k].requires_grad_(True)
        layers.append(L)

    def linear(L, x):
        if L["noisy"]:
            eps_w = f(L["eps_out"]).outer(f(L["eps_in"]))
            w = L["w_mu"] + L["w_sigma"] * eps_w
            b = L["b_mu"] + L["b_sigma"] * f(L["eps_out"])
        else:
            w, b = L["w_mu"], L["b_mu"]
        return torch.nn.functional.linear(x, w, b)

    x = torch.randn(batch, 2) * torch.tensor([0.5, 0.04])
    h = x
    for L in layers[: len(hidden)]:
        h = torch.relu(linear(L, h))
    if dueling:
        v = linear(layers[-2], h).view(batch, 1, atoms)
        a = linear(layers[-1], h).view(batch, actions, atoms)
        out = (v + a - a.mean(dim=1, keepdim=True)).reshape(batch, actions * atoms)
    else:
        out = linear(layers[-1], h)
    dy = torch.randn(batch, actions * atoms)
    (out * dy).sum().backward()
    js = []
    for L in layers:
        d = {"inp": L["inp"], "out": L["out"], "noisy": L["noisy"]}
        for k in ["w_mu", "b_mu", "w_sigma", "b_sigma"]:
            if k in L:
                d[k] = L[k].detach().tolist()
                d["grad_" + k] = L[k].grad.tolist()
        for k in ["eps_in", "eps_out"]:
            if k in L:
                d[k] = L[k].tolist()
        js.append(d)
    return {
        "name": name, "hidden": hidden, "actions": actions, "atoms": atoms,
        "dueling": dueling, "noisy_all": noisy_all, "batch": batch,
        "x": x.tolist(), "dy": dy.tolist(), "out": out.detach().tolist(), "layers": js,
    }


cases = [
    case("noisy head", [5], 3, 1, False, False),
    case("noisy dueling", [6, 4], 3, 1, True, False),
    case("noisy all, dueling C51", [6, 5], 3, 4, True, True),
    case("plain C51 dueling", [7], 3, 5, True, False),
]
out = pathlib.Path(__file__).resolve().parent.parent / "tests" / "data" / "torch_noisy.json"
out.write_text(json.dumps({"torch": torch.__version__, "cases": cases}))
print("torch", torch.__version__, "wrote", len(cases), "cases to", out)
