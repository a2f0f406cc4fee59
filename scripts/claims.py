#!/usr/bin/env python3
"""The paper's speed claim, variant against baseline, from a study's runs.csv, as docs/findings.md's
"Various environments" tables give it (issue 20).

    python3 scripts/claims.py results/cartpole/table3 "g0.99 paper | k=10 R*=500" "g0.99 paper | QL" ...

Arguments after the folder are pairs: a variant, then its baseline. For each pair and a metric
(A by default, `--metric first_success_episode` etc.; "never" counts as later than any episode):
- the medians of both, and their difference with a 95% percentile-bootstrap interval (2000
  resamples of each variant's runs, seeded, so the output is reproducible);
- P(better): the probability that a run of the variant is sooner than a run of the baseline (ties
  half; Vargha and Delaney's A), with a 95% interval from DeLong's variance;
- the verdict on the metric: "holds" when P(better)'s interval lies above 0.5 (sooner), "does not
  hold" when below, "no difference detected" when it holds 0.5; an interval of zero width (every
  pair of runs compares the same way) is printed as "degenerate" and the point decides;
- other metrics that disagree: those among B, C and first success on which the same comparison
  is significant and does not say what the verdict says (better or worse), with their P(better)
  (docs/statistics.md, "Verdicts name their metric").
Standard library only.
"""
import argparse
import bisect
import csv
import math
import pathlib
import random
import statistics

INF = float("inf")


def values(rows, variant, metric):
    xs = [INF if r[metric] == "" else float(r[metric]) for r in rows if r["variant"] == variant]
    if not xs:
        raise SystemExit(f"no runs of variant '{variant}' (check the name)")
    return xs


def value_of_a(rows, variant):
    # `a` is "lo-hi", the episodes of the first successful window; A is its end.
    out = []
    for r in rows:
        if r["variant"] != variant:
            continue
        out.append(INF if r["a"] == "" else float(r["a"].split("-")[-1]))
    if not out:
        raise SystemExit(f"no runs of variant '{variant}' (check the name)")
    return out


def p_better(xs, ys):
    """P(x < y) + P(x = y) / 2 and its DeLong standard error."""
    ys_sorted = sorted(ys)
    xs_sorted = sorted(xs)
    m, n = len(xs), len(ys)

    def beats(v, others, sooner):
        lo = bisect.bisect_left(others, v)
        hi = bisect.bisect_right(others, v)
        ties = hi - lo
        wins = (len(others) - hi) if sooner else lo
        return (wins + 0.5 * ties) / len(others)

    v10 = [beats(x, ys_sorted, True) for x in xs]
    v01 = [beats(y, xs_sorted, False) for y in ys]
    a = sum(v10) / m
    var = statistics.pvariance(v10) / m + statistics.pvariance(v01) / n
    return a, math.sqrt(var)


def median_diff_ci(xs, ys, rng, reps=2000):
    diffs = []
    for _ in range(reps):
        mx = statistics.median(rng.choices(xs, k=len(xs)))
        my = statistics.median(rng.choices(ys, k=len(ys)))
        diffs.append(mx - my if mx != INF or my != INF else 0.0)
    diffs.sort()
    return diffs[int(0.025 * reps)], diffs[int(0.975 * reps) - 1]


def fmt(x):
    if x == INF:
        return "never"
    if x == -INF:
        return "-never"
    return f"{x:g}"


# The metrics that a verdict on A is checked against: a comparison that goes significantly the
# other way on one of them is named beside the verdict (docs/statistics.md, "Verdicts name their
# metric").
OTHERS = ["B", "C", "first_success_episode"]
SHORT = {"first_success_episode": "first success"}


def lower_is_better(rows, variant, metric):
    """One value per run on the lower-is-better scale, never = inf (C negated: a run without B
    ranks below every C)."""
    out = []
    for r in rows:
        if r["variant"] != variant:
            continue
        if metric in ("A", "B"):
            cell = r[metric.lower()]
            out.append(INF if cell == "" else float(cell.split("-")[-1]))
        elif metric == "C":
            num, _, den = r["c"].partition("/")
            out.append(INF if r["c"] == "" or float(den) == 0 else -float(num) / float(den))
        else:
            out.append(INF if r[metric] == "" else float(r[metric]))
    if not out:
        raise SystemExit(f"no runs of variant '{variant}' (check the name)")
    return out


def fmt_p(x):
    """A probability to three decimals, or to one significant digit near 0 and 1, where three
    decimals would print an interval as [0.000, 0.000]."""
    if x in (0.0, 1.0) or 0.0005 <= x <= 0.9995:
        return f"{x:.3f}"
    return f"{x:.0e}" if x < 0.5 else f"1 − {1 - x:.0e}"


def verdict(pb, se):
    """The words of docs/statistics.md for P(better) and its DeLong standard error."""
    lo, hi = max(0.0, pb - 1.96 * se), min(1.0, pb + 1.96 * se)
    if se == 0:  # every pair compares the same way: the interval says nothing, the point does
        lo = hi = pb
    return ("holds" if lo > 0.5 else "does not hold" if hi < 0.5 else "no difference detected"), lo, hi


def print_table(rows, pairs, metric="A"):
    """The claim table for (variant, baseline) pairs: what main prints, and what docs/findings.md's
    generated blocks hold (scripts/check_claims.py)."""
    get = (lambda v: value_of_a(rows, v)) if metric == "A" else (lambda v: values(rows, v, metric))
    rng = random.Random(20)
    print(f"| variant | baseline | median {metric} | baseline's | difference [95% CI] | P(better) [95% CI] | verdict on {metric} | other metrics that disagree |")
    print("|---|---|---|---|---|---|---|---|")
    for v, b in pairs:
        xs, ys = get(v), get(b)
        mx, my = statistics.median(xs), statistics.median(ys)
        lo, hi = median_diff_ci(xs, ys, rng)
        d = mx - my if mx != INF or my != INF else 0.0
        pb, se = p_better(xs, ys)
        words, plo, phi = verdict(pb, se)
        interval = "degenerate" if se == 0 else f"[{fmt_p(plo)}, {fmt_p(phi)}]"
        other = []
        for m in OTHERS:
            if m == metric:
                continue
            opb, ose = p_better(lower_is_better(rows, v, m), lower_is_better(rows, b, m))
            w, _, _ = verdict(opb, ose)
            if w != "no difference detected" and w != words:
                other.append(f"{SHORT.get(m, m)} {'better' if w == 'holds' else 'worse'} ({fmt_p(opb)})")
        cell = lambda name: name.replace("|", "\\|")
        print(f"| {cell(v)} | {cell(b)} | {fmt(mx)} | {fmt(my)} | {fmt(d)} [{fmt(lo)}, {fmt(hi)}] | "
              f"{fmt_p(pb)} {interval} | {words} | {', '.join(other) or '–'} |")


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("folder")
    p.add_argument("pairs", nargs="+", help="variant baseline [variant baseline ...]")
    p.add_argument("--metric", default="A", help="A (default) or a runs.csv column")
    a = p.parse_args()
    if len(a.pairs) % 2:
        p.error("give pairs: a variant, then its baseline")
    rows = list(csv.DictReader(open(pathlib.Path(a.folder) / "runs.csv")))
    print_table(rows, list(zip(a.pairs[::2], a.pairs[1::2])), a.metric)


if __name__ == "__main__":
    main()
