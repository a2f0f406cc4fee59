"""Verdicts computed from a study's runs by docs/statistics.md's rule, and README's findings table
generated from one findings file (results/findings.toml). Imported by scripts/check_claims.py,
whose expressions call `verdict(...)` and whose README block is `<!--gen findings_table()-->`.

A comparison of a variant with its baseline on a metric is **better** when the Holm-corrected
Mann-Whitney p is below 0.05 and P(better) above 0.5, **worse** when the p is below 0.05 and
P(better) below 0.5, and **no difference detected** otherwise (an uncorrected interval alone
carries no finding). P(better) and the Holm p are the study report's, against the baseline each
variant has there; a metric the report does not test (`policy_value`) is tested here, by the
reports' own Mann-Whitney test, Holm over the comparisons the verdict names.

A claim over several comparisons (every k, every R*) holds when every comparison is better on
its metric, does not hold when every one is worse, and is otherwise said as counts. The verdict
then names each other metric on which comparisons go significantly the other way, with how many
and their P(better).
"""

import tomllib

from table2 import holm

ALPHA = 0.05
# The metrics a verdict looks at beside its own (docs/statistics.md, "Verdicts name their metric").
OTHERS = ("A", "B", "C", "first_success_episode")
NAMES = {
    "A": "A", "B": "B", "C": "C", "first_success_episode": "first success",
    "first_optimal_episode": "first optimal episode", "policy_value": "the final policy's value",
    "re_success": "re-success", "eval_success_rate": "greedy success",
}


def name(metric):
    return NAMES.get(metric, metric)


def mann_whitney_p(xs, ys):
    """Two-sided Mann-Whitney p as src/stats.rs computes the reports' (check_claims'
    `mann_whitney_p_ftql`), so a test computed here is the one a report would have made."""
    import check_claims
    return check_claims.mann_whitney_p_ftql(xs, ys)


def classify(pb, p):
    if p is None or pb is None or p >= ALPHA:
        return "none"
    return "better" if pb > 0.5 else "worse" if pb < 0.5 else "none"


def tests(study, variants, metric, baseline=None, vs=None):
    """[(P(better), Holm p)] of each variant against its baseline on `metric`: the report's, or,
    against `vs(v)` (a function of the variant's name) or where the report has no test on the
    metric against `baseline(v)`, computed here."""
    against = vs or baseline
    if vs is None and (variants[0], metric, "mann_whitney_p_holm") in study.tidy:
        return [(study.stat(v, metric, "prob_better_than_baseline"),
                 study.stat(v, metric, "mann_whitney_p_holm")) for v in variants]
    if against is None:
        raise ValueError(f"{study}'s report has no test on {metric}: give verdict a baseline")
    pbs = [study.pb(v, against(v), metric) for v in variants]
    ps = holm([mann_whitney_p(study.lower(v, metric), study.lower(against(v), metric))
               for v in variants])
    return list(zip(pbs, ps))


def better(study, variants, metric="A", vs=None):
    """The variants whose comparison on `metric` is better (module docs)."""
    got = tests(study, list(variants), metric, vs=vs)
    return [v for v, (pb, p) in zip(variants, got) if classify(pb, p) == "better"]


# docs/statistics.md's equivalence margin, fixed before looking: the 90% interval of P(better)
# within it.
MARGIN = (0.44, 0.56)


def sameness(xs, ys, lower_better=True):
    """"the same" only by the equivalence test (two one-sided tests: the 90% DeLong interval of
    P(better) inside MARGIN); otherwise "different" (Mann-Whitney p below 0.05) or "no
    difference detected", each with P(better) and its 90% interval."""
    import claims
    a, b = (xs, ys) if lower_better else ([-x for x in xs], [-y for y in ys])
    pb, se = claims.p_better(a, b)
    lo, hi = max(0.0, pb - 1.6448536269514722 * se), min(1.0, pb + 1.6448536269514722 * se)
    band = f"P(better) {pb:.2f}, 90% interval [{lo:.2f}, {hi:.2f}]"
    if MARGIN[0] < lo and hi < MARGIN[1]:
        return f"the same ({band}, inside [{MARGIN[0]}, {MARGIN[1]}])"
    if mann_whitney_p(a, b) < ALPHA:
        return f"different ({band})"
    return f"no difference detected, not shown the same ({band}, not inside [{MARGIN[0]}, {MARGIN[1]}])"


def _range(xs):
    lo, hi = min(xs), max(xs)
    return f"{lo:.3f}" if f"{lo:.3f}" == f"{hi:.3f}" else f"{lo:.3f}–{hi:.3f}"


def say(metric, primary, others):
    """The verdict's words from the tests: `primary` the [(P(better), Holm p)] of every
    comparison on `metric`, `others` {metric: the same list} for the other metrics."""
    kinds = [classify(pb, p) for pb, p in primary]
    n = len(kinds)
    if n == 0:
        raise ValueError("a verdict needs at least one comparison")
    better, worse = kinds.count("better"), kinds.count("worse")
    none = n - better - worse
    m = name(metric)
    if better == n:
        head, against = f"holds ({m})", "worse"
    elif worse == n:
        head, against = f"does not hold ({m})", "better"
    elif better == worse == 0:
        head, against = f"no difference detected ({m})", None
    else:
        rest = ([f"worse in {worse}"] if worse and better else []) + (
            [f"no difference detected in {none}"] if none else [])
        if better:
            head = f"holds in {better} of {n} ({m})"
            against = "worse"
        else:
            head = f"does not hold ({m}): worse in {worse} of {n}"
            against = "better"
        head += "".join(", " + r for r in rest)
    notes = []
    for om, got in others.items():
        ks = [classify(pb, p) for pb, p in got]
        of = "" if n == 1 else f" in {{}} of {n}"
        hit = [pb for (pb, _), k in zip(got, ks) if k == against or (against is None and k != "none")]
        if hit:
            way = "differs" if against is None else "the other way"
            notes.append(f"{name(om)} {way}{of.format(len(hit))} (P(better) {_range(hit)})")
        elif against is not None and all(k == "none" for k in ks):
            notes.append(f"{name(om)}: no difference detected (P(better) "
                         f"{_range([pb for pb, _ in got])})")
    return head + ("; " + ", ".join(notes) if notes else "")


def verdict(study, variants, metric="A", others=OTHERS, baseline=None, vs=None):
    """The verdict on `metric` of every variant against its baseline in the study's report
    (module docs), with the other metrics that disagree: "holds (A); B the other way in 9 of 18
    (P(better) 0.296–0.435)". `baseline(v)` names the baseline where the report has no test,
    `vs(v)` one to test against instead of the report's."""
    variants = list(variants)
    if not variants:
        raise ValueError("a verdict needs at least one comparison")
    rest = {}
    for om in others:
        if om == metric:
            continue
        try:
            rest[om] = tests(study, variants, om, baseline, vs)
        except (ValueError, KeyError):
            continue  # the study does not measure it
    return say(metric, tests(study, variants, metric, baseline, vs), rest)


def verdict_of(table, pairs, metric, others=()):
    """The verdict from a table of tests {(variant, baseline, metric): (P(better), p, Holm p)}
    (scripts/table2.py's, through check_claims' `table2_tests`) over `pairs`."""
    got = lambda m: [(table[(a, b, m)][0], table[(a, b, m)][2]) for a, b in pairs]
    tested = [m for m in others if m != metric and all((a, b, m) in table for a, b in pairs)]
    return say(metric, got(metric), {m: got(m) for m in tested})


def num(x):
    """A count or median as README prints it: 1,830; 146.5; never."""
    if x == float("inf"):
        return "never"
    return f"{x:,.0f}" if x == int(x) else f"{x:,.1f}"


def pc(x, digits=1):
    """A share as a percentage: 0.992 -> 99.2%."""
    return f"{100 * x:.{digits}f}%"


def span(xs, fmt="{:.1f}", sep="–"):
    """The least and the most of `xs`, formatted: "1.9–3.6" (one value if they print alike)."""
    lo, hi = fmt.format(min(xs)), fmt.format(max(xs))
    return lo if lo == hi else f"{lo}{sep}{hi}"


def quote(text):
    """A number quoted from the paper: the text itself, when the paper's copy in docs/paper/
    holds it."""
    import check_claims
    if check_claims.paper_says(text) is None:
        raise check_claims.ClaimError(f"the paper does not say {text!r}")
    return text


def findings_table(path="results/findings.toml"):
    """README's findings table from the findings file: each claim's cells, their `{...}` parts
    Python expressions over the file's studies (formatted as a format string formats them), the
    verdict an expression calling `verdict`."""
    import check_claims
    root = check_claims.ROOT
    doc = tomllib.loads((root / path).read_text())
    env = dict(check_claims.HELPERS)
    env.update(verdict=verdict, verdict_of=verdict_of, better=better,
               sameness=sameness, num=num, pc=pc, span=span, quote=quote)
    for alias, target in doc["studies"].items():
        env[alias] = (check_claims.Table(root / target) if target.endswith(".csv")
                      else check_claims.Study.of(root / target))
    cols = doc["columns"]
    lines = ["| " + " | ".join(c["title"] for c in cols) + " |",
             "|" + "---|" * len(cols)]
    for row in doc["claim"]:
        cells = []
        for c in cols:
            text = row.get(c["key"], "")
            if c["key"] == "verdict":
                text = eval(text, env)
            else:
                text = eval("f" + repr(text), env)
            cells.append(text.replace("|", "\\|") if c["key"] == "verdict" else text)
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)
