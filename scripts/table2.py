#!/usr/bin/env python3
"""The paper's Table 2 beside our numbers (results/table2/README.md), from a study's runs.csv.

    python3 scripts/table2.py results/table2 > results/table2/table.md
    python3 scripts/table2.py results/cartpole/table2 > results/cartpole/table2/table.md

The perturbation columns are the study's `eval_success_*` columns, whichever environment's suite
(src/learn/robustness.rs) they come from.

Per row: the paper's words, then the median and a distribution-free 95% interval of the median
(order statistics: for n runs, the ranks k and n + 1 - k with the largest k whose binomial
coverage is at least 95%; "never" counts as later than any run) for the first successful episode,
the environment steps and the wall time to it (per learner: a tabular batch group's clock divided
by its lanes); then the median greedy success rate, plain and under each perturbation, with its
interval. Then the comparisons between deep learners (PAIRS): for first success (sooner is better,
"never" worst), plain greedy success and greedy success under the weaker actuator (Mountain Car's
force 0.0008, CartPole's force_mag 8, Acrobot's heavier lower link; higher is better), the
probability that a run of the first beats a run of the second (ties half) and a two-sided
Mann-Whitney p value (normal approximation with the tie correction), uncorrected and with Holm's
correction over every test printed. Standard library only.
"""
import csv
import itertools
import math
import pathlib
import sys

PAPER = {
    "QL": ("Slow (especially in large state-action spaces)",
           "Moderate (sensitive to learning rate, exploration strategy, and reward scaling)"),
    "FTQL paper k=10": ("Faster than QL (finite-time constraints)",
                        "Highest (dynamic hyperparameter tuning, noise resilience)"),
    "DQN": ("Faster (neural network approximates Q-values)",
            "Moderate-High (stabilized by experience replay and target networks)"),
    "Double DQN": ("Faster (reduces than DQN overestimation bias)",
                   "High (mitigates DQN's overestimation issues)"),
    "Dueling DQN": ("Fast (separates state value and advantage functions)",
                    "High (robust to state-value changes)"),
    "Rainbow": ("Fastest among DQN", "Highest (most robust DQN variant)"),
}
INF = float("inf")

# (first, second): does the first differ from the second?
PAIRS = [
    ("FT-DQN k=10", "DQN"),
    ("FT-Rainbow k=10", "Rainbow"),
    ("Rainbow", "DQN"),
    ("Rainbow", "Rainbow without noisy nets"),
    ("Dueling DQN", "DQN"),
    ("Double DQN", "DQN"),
]
# The deep learners against QL (the paper's "faster than QL"), one family of their own; against
# QL at gamma 0.99 too where the study has that row.
DEEP = ["DQN", "Double DQN", "Dueling DQN", "Rainbow"]
DEEP_QL_PAIRS = [(d, "QL") for d in DEEP] + [(d, "QL g0.99") for d in DEEP]
# Algorithm 2 against QL at the same gamma, in studies that have a gamma 0.99 pair of rows (the
# other environments'), tested on their own.
TABULAR_PAIRS = [
    ("FTQL paper k=10", "QL"),
    ("FTQL paper k=10 g0.99", "QL g0.99"),
]
# The perturbation columns of each environment's suite, as the table names them.
LABELS = {
    "eval_success_action_noise": "action noise 0.1",
    "eval_success_velocity_noise": "velocity noise 0.001",
    "eval_success_force": "force 0.0008",
    "eval_success_gravity": "gravity 0.0028",
    "eval_success_force_mag": "force_mag 8",
    "eval_success_wide_start": "start range x2",
    "eval_success_torque_noise": "torque noise 0.2",
    "eval_success_link_mass_2": "link_mass_2 1.2",
}
# The weaker actuator of each suite, the third test.
ACTUATOR = ["eval_success_force", "eval_success_force_mag", "eval_success_link_mass_2"]


def labels(header):
    """The perturbation columns' labels for this environment's suite."""
    out = dict(LABELS)
    if "eval_success_force_mag" in header:
        out["eval_success_gravity"] = "gravity 10.976"
        out["eval_success_wide_start"] = "start ±0.1"
    elif "eval_success_torque_noise" in header:
        out["eval_success_wide_start"] = "start ±0.2"
    return out


def tests(header):
    """(column, label, whether lower is better) of the comparisons."""
    act = next(c for c in ACTUATOR if c in header)
    return [
        ("first_success_episode", "first success", True),
        ("eval_success_rate", "plain greedy success", False),
        (act, LABELS[act], False),
    ]


def mann_whitney(xs, ys, lower_better):
    """P(a run of xs beats a run of ys), ties half, and the two-sided normal-approximation p."""
    n1, n2 = len(xs), len(ys)
    if lower_better:
        xs, ys = [-x for x in xs], [-y for y in ys]
    u = sum((x > y) + 0.5 * (x == y) for x in xs for y in ys)
    n = n1 + n2
    ties = sum(t ** 3 - t for t in (len(list(g)) for _, g in itertools.groupby(sorted(xs + ys))))
    var = n1 * n2 / 12 * ((n + 1) - ties / (n * (n - 1)))
    if var <= 0:
        return u / (n1 * n2), 1.0
    z = (u - n1 * n2 / 2) / math.sqrt(var)
    return u / (n1 * n2), math.erfc(abs(z) / math.sqrt(2))


def holm(ps):
    """Holm's step-down adjusted p values, in the order given."""
    order = sorted(range(len(ps)), key=lambda i: ps[i])
    adj, running = [0.0] * len(ps), 0.0
    for rank, i in enumerate(order):
        running = max(running, min(1.0, (len(ps) - rank) * ps[i]))
        adj[i] = running
    return adj


def ci_ranks(n):
    """Largest k with P(B(n, 1/2) < k) * 2 <= 0.05: the interval is (x_(k), x_(n+1-k))."""
    best = None
    for k in range(1, n // 2 + 1):
        tail = sum(math.comb(n, i) for i in range(k)) / 2 ** n
        if 2 * tail <= 0.05:
            best = k
    return best


def coverage(n, k):
    """The probability that ranks k and n + 1 - k of n runs hold the median: at least 95% by the
    choice of k, and more for few runs (97.9% for ranks 2 and 9 of 10)."""
    return 1 - 2 * sum(math.comb(n, i) for i in range(k)) / 2 ** n


def median_ci(xs):
    xs = sorted(xs)
    n = len(xs)
    if n == 0:
        return None
    med = xs[n // 2] if n % 2 else (xs[n // 2 - 1] + xs[n // 2]) / 2
    k = ci_ranks(n)
    lo, hi = (xs[k - 1], xs[n - k]) if k else (-INF, INF)
    return med, lo, hi


def fmt(t, scale=1.0, dec=0, unit=""):
    if t is None:
        return "–"
    f = lambda x: "never" if x == INF else ("?" if x == -INF else f"{x * scale:,.{dec}f}{unit}")
    return f"{f(t[0])} [{f(t[1])}–{f(t[2])}]"


def num(r, k):
    return INF if r.get(k, "") == "" else float(r[k])


def load(folder):
    """A study's runs (dicts), its csv header and its variants in order."""
    reader = csv.DictReader(open(pathlib.Path(folder) / "runs.csv"))
    rows = list(reader)
    return rows, reader.fieldnames, list(dict.fromkeys(r["variant"] for r in rows))


def families(header, names):
    """The test families that the tables print, each Holm-corrected on its own: (tests, pairs,
    what)."""
    out = [(tests(header), PAIRS, "deep learners"),
           (tests(header)[:1], DEEP_QL_PAIRS, "deep learners and QL")]
    if "QL g0.99" in names:
        out.append((tests(header), TABULAR_PAIRS, "Algorithm 2 and QL"))
    return out


def main(folder=None):
    """Prints the table and the comparisons of the study in `folder` (default: the argument)."""
    rows, header, names = load(folder or sys.argv[1])
    perturbed = [c for c in header if c.startswith("eval_success_") and c != "eval_success_rate"]
    names_of = labels(header)
    print("| row | the paper: convergence speed | our first success: episode | env steps | wall s per learner | never | the paper: robustness | greedy success: plain | "
          + " | ".join(names_of.get(c, c) for c in perturbed) + " |")
    print("|---|---|---|---|---|---|---|---|" + "---|" * len(perturbed))
    for name in names:
        rs = [r for r in rows if r["variant"] == name]
        words = PAPER.get(name, ("–", "–"))
        ep = median_ci([num(r, "first_success_episode") for r in rs])
        st = median_ci([num(r, "steps_to_first_success") for r in rs])
        wall = median_ci([num(r, "wall_ns_to_first_success") / float(r.get("group_lanes") or 1) for r in rs])
        never = sum(1 for r in rs if r["first_success_episode"] == "")
        ev = lambda k: median_ci([float(r[k]) for r in rs if r.get(k, "") != ""])
        cols = [fmt(ev(k), 100, 0, "%")
                for k in ["eval_success_rate"] + perturbed]
        print(f"| {name} | {words[0]} | {fmt(ep)} | {fmt(st)} | {fmt(wall, 1e-9, 3)} | {never}/{len(rs)} | {words[1]} | " + " | ".join(cols) + " |")
    n = len([r for r in rows if r["variant"] == names[0]])
    k = ci_ranks(n)
    ranks = (f"ranks {k} and {n + 1 - k} of {n}, which cover {100 * coverage(n, k):.1f}%" if k
             else f"none exists for {n} runs: '?'")
    print(f"\nMedians over {n} seeds; brackets: the interval of the median from order statistics "
          f"with coverage at least 95% ({ranks}). 'never' sorts after every success.")
    for family in families(header, names):
        comparisons(rows, names, *family)


def comparisons(rows, names, TESTS, PAIRS, what):
    """Prints one family's table; returns {(first, second, column): (P(better), p, Holm p)}."""
    pairs = [(a, b) for a, b in PAIRS if a in names and b in names]
    if not pairs:
        return {}
    cells = []
    for a, b in pairs:
        for col, _, lower in TESTS:
            xs = [num(r, col) for r in rows if r["variant"] == a]
            ys = [num(r, col) for r in rows if r["variant"] == b]
            cells.append(mann_whitney(xs, ys, lower))
    adj = holm([p for _, p in cells])
    print(f"\n## Comparisons between {what} ({len(cells)} tests)\n")
    print("| pair | " + " | ".join(f"{label}: P(better), p, Holm p" for _, label, _ in TESTS) + " |")
    print("|---|" + "---|" * len(TESTS))
    for i, (a, b) in enumerate(pairs):
        row = cells[i * len(TESTS):(i + 1) * len(TESTS)]
        h = adj[i * len(TESTS):(i + 1) * len(TESTS)]
        print(f"| {a} vs {b} | " + " | ".join(f"{pb:.2f}, {p:.3g}, {hp:.3g}" for (pb, p), hp in zip(row, h)) + " |")
    print("\nP(better): the probability that a run of the first learner beats a run of the second "
          "(sooner, or higher success; ties count half). p: two-sided Mann-Whitney, normal "
          "approximation with the tie correction; Holm p: corrected over every test in this table.")
    out = {}
    for i, (a, b) in enumerate(pairs):
        for j, (col, _, _) in enumerate(TESTS):
            pb, p = cells[i * len(TESTS) + j]
            out[(a, b, col)] = (pb, p, adj[i * len(TESTS) + j])
    return out


def tested(folder):
    """Every comparison of `main`'s tables, by (first, second, column), without printing."""
    import contextlib
    import io
    rows, header, names = load(folder)
    out = {}
    with contextlib.redirect_stdout(io.StringIO()):
        for family in families(header, names):
            out.update(comparisons(rows, names, *family))
    return out


if __name__ == "__main__":
    main()
