#!/usr/bin/env python3
"""Check every number that README.md, docs/ and results/**/README.md state about committed results
against the committed data (issue 30; the conventions: docs/statistics.md).

    python3 scripts/check_claims.py            # check everything; exit 1 on a disagreement
    python3 scripts/check_claims.py --write    # rewrite the generated blocks from the data
    python3 scripts/check_claims.py --untied   # also list every number not tied to data
    python3 scripts/check_claims.py README.md  # check only the files named

A text ties its numbers to the data in three ways, all of them HTML comments that Markdown does not
render:

- **A checked number**: `1830<!--=T3.median('QL', 'A')-->`. The number right before the comment
  (`1,830`, `62.3%`, `−74.7`, `3e-172`, `1.2 × 10⁻⁵`, `never`) is compared with the expression's
  value to the precision printed: `62.3` agrees with 62.25 to 62.35. The expression is Python,
  evaluated with the file's studies bound to names (below) and the helpers of this module. Its
  value may be a number, `inf` (for `never`), a string (equal to the text), a bool (True: a
  stated inequality such as `p below 1e-260<!--=T.holm(...) < 1e-260-->` holds; the stated number
  must be one of the condition's literals, its bound), a list or set
  (the number is one of them: a setting that several variants have), or `about(x, rel)`.
  A `|` inside a table cell's expression is written `\\|`, as Markdown tables want.
- **A generated block**: `<!--gen EXPR-->` on its own line, the block, `<!--/gen-->`. EXPR gives
  the block's text (a table from `scripts/claims.py`, say); the check is equality, and `--write`
  puts the computed text in.
- **Computed words**: `<!--say EXPR-->words<!--/say-->` in a sentence or a table cell. EXPR gives
  the words (a verdict from `verdict(...)`, say); the check is equality up to white space, and
  `--write` puts the computed words in. A verdict is never typed: it is said this way.
- **A setting stated as such** (`k = 10`, `gamma 0.99`, `R* = 500`, `500 seeds`, ...) is
  checked against the configuration of the file's studies without a comment: the value must be one
  that some variant of the studies its sentence names has, those whose names the ties of its
  paragraph or list item use (every study the file binds where it has no tie).

`<!--claims T3=results/table3 C=cartpole/table3-->` (anywhere in a file, paths relative to the
file) binds names: a folder is a `Study` (its `runs.csv` or `runs.csv.gz`, `study.json`, the
report's tidy csv and json), a `.csv` a `Table` (any csv with a header), a `.md` an `MdTable` (the
first table of a committed generated Markdown file). Helpers for expressions: `pct`, `about`,
`upper_bound_share` (Clopper-Pearson), `exact_mw_p`, `p_better`, `rows_differ`, `paper_says`
(the paper's copy in docs/paper/), `model_meta`, and the table generators `claims_table`,
`table2_md`, `table2_tests`, `metric_table`, `change_table`, `report_table`, `sb3_table`,
`stage_table`, `ambiguity_summary`, `models_table`, `gallery_table`.

The findings are a file's text between `<!--findings-->` and `<!--/findings-->`, or, in a results
README with no such marks, the whole file less what `<!--record-->` and `<!--/record-->` mark
as a record of how the runs were made (docs/statistics.md, "Stated numbers"). Every number
there that no comment, block or setting ties is untied, and an untied number fails the check as a
disagreement does. Numbers written as words count ("twelve variants", "a hundred times", "four
tenths"; not "one", which is a pronoun as often), and a word can be tied as digits are
(`twelve<!--=len(...)-->`). Numbers that the code defines (`DEFINITIONS`: B's "three in a row",
the curves' "fifty points", the SB3 comparison's "three checks", how many values of k or discounts
a file's studies have, the benchmark's thread counts) are checked against the code. A p value,
and any number below 1 in size, agrees only in its significant digits: "0.1%" is not 0.05%, and
"Holm p 1" is not 0.5. names (Table 3, Algorithm 2,
CartPole-v1, issue 23, seed 6, version numbers) are not numbers. Every study a file binds is also
checked against itself: its report's n, share never and quartiles against its runs. Relative
links in every checked file must resolve to files git tracks, and their anchors to headings.
Generated blocks and those self-checks are cached in target/claims-cache.
Standard library only.
"""
import argparse
import bisect
import csv
import gzip
import hashlib
import io
import json
import math
import os
import pathlib
import re
import statistics
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "scripts"))
import compare_sb3  # noqa: E402  (the SB3 checks' one definition)
INF = float("inf")
# Metrics where higher is better.
# `policy_value`: the final greedy policy's exact value on a toy-text task (docs#exact-values).
HIGHER = {"C", "after_change", "eval_success_rate", "eval_mean_return", "policy_value"}

# ---------------------------------------------------------------------------------------------
# The data


def _num(s):
    if s is None or s == "" or s == "never":
        return INF
    return float(s)


def _window_end(s):
    # `a` and `b` are "lo-hi", the episodes of a window; A and B are its end.
    return INF if s == "" else float(s.split("-")[-1])


def _fraction(s):
    if s == "":
        return INF
    n, d = s.split("/")
    return INF if float(d) == 0 else float(n) / float(d)  # 0/0: no window after B


def quantile(sorted_xs, p):
    """src/stats.rs's quantile: numpy's linear interpolation, with `inf` for "never"."""
    n = len(sorted_xs)
    h = (n - 1) * p
    lo, hi = math.floor(h), math.ceil(h)
    a, b = sorted_xs[lo], sorted_xs[hi]
    if lo == hi or a == b:
        return a
    if b == INF:
        return INF if h - lo > 0 else a
    return a + (h - lo) * (b - a)


def p_better(xs, ys, lower_better=True):
    """P(a run of xs beats a run of ys), ties half (Vargha-Delaney's A), and DeLong's 95% interval,
    clipped to [0, 1]: src/stats.rs's `effect`, through scripts/claims.py's computation."""
    import claims
    if not lower_better:
        xs, ys = [-x for x in xs], [-y for y in ys]
    a, se = claims.p_better(xs, ys)
    z = 1.959963984540054
    return a, (max(0.0, a - z * se), min(1.0, a + z * se))


def mann_whitney_p_ftql(xs, ys):
    """src/stats.rs's two-sided Mann-Whitney p: the exact permutation p up to 50 values a side,
    else the normal approximation with the tie correction and a continuity correction."""
    n1, n2 = len(xs), len(ys)
    if n1 <= 50 and n2 <= 50:
        return exact_mw_p(xs, ys)
    pooled = sorted([(x, 0) for x in xs] + [(y, 1) for y in ys], key=lambda t: t[0])
    n, r1, tie, i = len(pooled), 0.0, 0.0, 0
    while i < n:
        j = i
        while j < n and pooled[j][0] == pooled[i][0]:
            j += 1
        r1 += (i + 1 + j) / 2 * sum(1 for k in range(i, j) if pooled[k][1] == 0)
        tie += (j - i) ** 3 - (j - i)
        i = j
    u = r1 - n1 * (n1 + 1) / 2
    var = n1 * n2 / 12 * ((n + 1) - tie / (n * (n - 1)))
    if var <= 0:
        return 1.0
    d = u - n1 * n2 / 2
    z = (d + (-0.5 if d > 0 else 0.5 if d < 0 else 0.0)) / math.sqrt(var)
    return min(1.0, math.erfc(abs(z) / math.sqrt(2)))


def _close_p(a, b):
    """Two p values alike to a millionth of their size (or both below 1e-290, where doubles
    underflow differently)."""
    return (a < 1e-290 and b < 1e-290) or abs(a - b) <= 1e-6 * max(abs(b), 1e-300)


class Study:
    """A committed study's folder: runs, configuration and the report's tidy statistics. One
    object a folder (`Study.of`), so that a run of the checker reads each folder once."""

    _known = {}

    @classmethod
    def of(cls, folder):
        key = pathlib.Path(folder).resolve()
        if key not in cls._known:
            cls._known[key] = cls(key)
        return cls._known[key]

    def __init__(self, folder):
        self.folder = pathlib.Path(folder)
        if not self.folder.is_dir():
            raise ClaimError(f"no study folder {rel(self.folder)}")
        self._rows = None
        self._by = None
        self._values = {}
        self._tidy = None
        self._cfg = None

    def __repr__(self):
        return f"Study({rel(self.folder)})"

    # -- raw data: each run a tuple in `runs.csv`'s column order (dicts only when asked for:
    # a million of them would cost seconds)
    def _load(self):
        if self._by is None:
            plain, packed = self.folder / "runs.csv", self.folder / "runs.csv.gz"
            if plain.exists():
                text = plain.read_text()
            elif packed.exists():
                text = gzip.decompress(packed.read_bytes()).decode()
            else:
                raise ClaimError(f"{rel(self.folder)} has no runs.csv")
            reader = csv.reader(io.StringIO(text))
            self.header = next(reader)
            self.index = {c: i for i, c in enumerate(self.header)}
            self._by = {}
            for r in reader:
                self._by.setdefault(r[0], []).append(r)

    @property
    def rows(self):
        """Every run as a dict (column name to text)."""
        if self._rows is None:
            self._load()
            self._rows = [dict(zip(self.header, r)) for rs in self._by.values() for r in rs]
        return self._rows

    @property
    def variants(self):
        self._load()
        return list(self._by)

    def tuples(self, variant=None):
        """Every run of a variant (or of the study) as a tuple in the csv's column order."""
        self._load()
        if variant is None:
            return [r for rs in self._by.values() for r in rs]
        if variant not in self._by:
            raise ClaimError(f"{rel(self.folder)} has no variant {variant!r} "
                             f"(it has: {', '.join(self._by)})")
        return self._by[variant]

    def column(self, variant, name):
        """One column's text, run by run."""
        rs = self.tuples(variant)
        if name not in self.index:
            raise ClaimError(f"{rel(self.folder)}/runs.csv has no column {name!r}")
        i = self.index[name]
        return [r[i] for r in rs]

    def each(self, pattern):
        """The variants whose names match a glob (`*` any text)."""
        rx = re.compile("^" + ".*".join(map(re.escape, pattern.split("*"))) + "$")
        out = [v for v in self.variants if rx.match(v)]
        if not out:
            raise ClaimError(f"{rel(self.folder)}: no variant matches {pattern!r}")
        return out

    def values(self, variant, metric):
        """One value per run, sorted; `inf` where the run never got there. Metrics: A, B (a
        window's end), C (a share), any runs.csv column."""
        key = (variant, metric)
        if key not in self._values:
            self._values[key] = self._compute_values(variant, metric)
        return self._values[key]

    def _compute_values(self, variant, metric):
        if metric in ("A", "B"):
            xs = [_window_end(c) for c in self.column(variant, metric.lower())]
        elif metric == "C":
            xs = [_fraction(c) for c in self.column(variant, "c")]
        else:
            xs = [_fraction(c) if "/" in c else _num(c) for c in self.column(variant, metric)]
        return sorted(xs)

    def lower(self, variant, metric):
        """Values on the lower-is-better scale, never = inf: C and after_change negated, as
        src/study/analysis.rs ranks them (a run without B ranks below every C)."""
        xs = self.values(variant, metric)
        if metric in HIGHER:
            key = (variant, metric, "lower")
            if key not in self._values:
                self._values[key] = sorted(INF if x == INF else -x for x in xs)
            xs = self._values[key]
        return xs

    # -- order statistics, counts, means
    def n(self, variant=None):
        return len(self.tuples(variant))

    def q(self, variant, metric, p):
        if metric in HIGHER:
            x = quantile(self.lower(variant, metric), 1 - p)
            return INF if x == INF else -x
        return quantile(self.values(variant, metric), p)

    def median(self, variant, metric):
        return self.q(variant, metric, 0.5)

    def never(self, variant, metric="A"):
        """How many runs never got there."""
        return sum(1 for x in self.values(variant, metric) if x == INF)

    def ever(self, variant, metric="A"):
        return self.n(variant) - self.never(variant, metric)

    def share_never(self, variant, metric="A"):
        return self.never(variant, metric) / self.n(variant)

    def mean(self, variant, metric):
        """The mean over the runs that got there (the report's convention)."""
        xs = [x for x in self.values(variant, metric) if x != INF]
        return sum(xs) / len(xs) if xs else INF

    def total(self, column, variant=None):
        return sum(float(c) for c in self.column(variant, column) if c != "")

    def where(self, variant, column, value):
        """Seeds of the runs whose column has this value ("" for empty)."""
        return [int(seed) for seed, c in zip(self.column(variant, "seed"), self.column(variant, column))
                if c == value]

    # -- comparisons
    def pb(self, variant, baseline, metric="A"):
        """P(a run of the variant is better than a run of the baseline), ties half."""
        return p_better(self.lower(variant, metric), self.lower(baseline, metric))[0]

    def pb_ci(self, variant, baseline, metric="A"):
        return p_better(self.lower(variant, metric), self.lower(baseline, metric))[1]

    # -- the report's tidy csv (made by ftql from the same runs; `consistency` checks it)
    @property
    def tidy(self):
        if self._tidy is None:
            self._tidy = {}
            for f in sorted(self.folder.glob("*.csv")):
                with open(f) as fh:
                    head = fh.readline().strip()
                    if head != "variant,metric,statistic,value":
                        continue
                    for r in csv.DictReader(fh, fieldnames=head.split(",")):
                        v = r["value"]
                        self._tidy[(r["variant"], r["metric"], r["statistic"])] = (
                            None if v == "" else float(v))
        return self._tidy

    def stat(self, variant, metric, statistic):
        key = (variant, metric, statistic)
        if key not in self.tidy:
            raise ClaimError(f"{rel(self.folder)}'s report has no {statistic} of {metric} for {variant!r}")
        return self.tidy[key]

    def holm(self, variant, metric="A"):
        """The report's Holm-corrected Mann-Whitney p of the variant against its baseline."""
        return self.stat(variant, metric, "mann_whitney_p_holm")

    def mw_p(self, variant, metric="A"):
        return self.stat(variant, metric, "mann_whitney_p")

    # -- configuration
    @property
    def config(self):
        if self._cfg is None:
            f = self.folder / "study.json"
            self._cfg = json.loads(f.read_text())["body"]["study"] if f.exists() else None
        return self._cfg

    @property
    def seeds(self):
        return self.config["seeds"]

    def cfg(self, variant, path):
        for v in self.config["variants"]:
            if v["name"] == variant:
                return _dig(v["cfg"], path)
        raise ClaimError(f"{rel(self.folder)}/study.json has no variant {variant!r}")

    def paper(self, variant, key):
        """The paper's own number for a variant, as the study file records it (Table 3's
        `speed_increase_pct`, `a.hi`, ...)."""
        for v in self.config["variants"]:
            if v["name"] == variant:
                x = _dig(v.get("paper") or {}, key)
                if x is None:
                    raise ClaimError(f"{rel(self.folder)}: no paper value {key!r} for {variant!r}")
                return x
        raise ClaimError(f"{rel(self.folder)}/study.json has no variant {variant!r}")

    def cfgs(self, path):
        """Every value the variants have at a configuration path ('finite_time.k', 'gamma')."""
        out = set()
        for v in (self.config or {}).get("variants", []):
            x = _dig(v["cfg"], path)
            if x is not None:
                out.add(x)
        return out

    @property
    def report(self):
        """The report's json (the one with `meta`): wall time, steps, machine."""
        if not hasattr(self, "_report"):
            self._report = None
            for f in sorted(self.folder.glob("*.json")):
                if f.name == "study.json":
                    continue
                d = json.loads(f.read_text())
                if isinstance(d, dict) and "meta" in d:
                    self._report = d
        if self._report is None:
            raise ClaimError(f"{rel(self.folder)} has no report json")
        return self._report

    def meta(self, path):
        """A value of the report's `meta` ('wall_secs', 'total_steps', 'machine.cpu')."""
        x = _dig(self.report["meta"], path)
        if x is None:
            raise ClaimError(f"{rel(self.folder)}'s report has no meta {path!r}")
        return x

    def consistency(self):
        """The report's tidy statistics against the runs: n, share never, quartiles, P(better)."""
        bad = []
        for (variant, metric, statistic), value in self.tidy.items():
            if statistic not in ("n", "share_never", "median", "q25", "q75") or value is None:
                continue
            if variant not in self.variants:
                continue
            try:
                xs = self.values(variant, metric)
            except ClaimError:
                continue
            if statistic == "n":
                got = len(xs)
            elif statistic == "share_never":
                got = (len(xs) - bisect.bisect_left(xs, INF)) / len(xs)
            else:
                got = self.q(variant, metric, {"median": 0.5, "q25": 0.25, "q75": 0.75}[statistic])
            if not (got == value or abs(got - value) <= 1e-9 * max(1.0, abs(value))):
                bad.append(f"{variant} {metric} {statistic}: report {value}, runs {got}")
        return bad + self.tests_from_runs()

    def tests_from_runs(self):
        """The report's tests against the runs, recomputed here: per variant with a baseline and
        metric, P(better) and DeLong's interval, the Mann-Whitney p (src/stats.rs's: exact up to
        50 runs a side, else normal with the tie correction and a continuity correction), and
        Holm's correction over each metric's comparisons in the study."""
        bad, family = [], {}
        base = {v["name"]: v.get("baseline") for v in self.report.get("variants", [])}
        effects = {(v["name"], m["metric"]): m for v in self.report.get("variants", [])
                   for m in v.get("metrics", [])}
        for (variant, metric, statistic), value in sorted(self.tidy.items()):
            if statistic != "mann_whitney_p" or value is None or not base.get(variant):
                continue
            try:
                xs, ys = self.lower(variant, metric), self.lower(base[variant], metric)
            except (ClaimError, KeyError, ValueError):
                continue
            p = mann_whitney_p_ftql(xs, ys)
            family.setdefault(metric, []).append((variant, p))
            if not _close_p(p, value):
                bad.append(f"{variant} {metric} Mann-Whitney p: report {value}, runs {p}")
            pb, ci = p_better(xs, ys)
            want = self.tidy.get((variant, metric, "prob_better_than_baseline"))
            if want is not None and abs(pb - want) > 1e-9:
                bad.append(f"{variant} {metric} P(better): report {want}, runs {pb}")
            eff = (effects.get((variant, metric)) or {}).get("effect") or {}
            if eff.get("p_better_ci95") and max(abs(a - b) for a, b in zip(ci, eff["p_better_ci95"])) > 1e-9:
                bad.append(f"{variant} {metric} P(better)'s interval: report {eff['p_better_ci95']}, runs {list(ci)}")
        import table2
        for metric, tests in family.items():
            for (variant, _), h in zip(tests, table2.holm([p for _, p in tests])):
                want = self.tidy.get((variant, metric, "mann_whitney_p_holm"))
                if want is not None and not _close_p(h, want):
                    bad.append(f"{variant} {metric} Holm p: report {want}, runs {h}")
        return bad


class Table:
    """Any committed csv with a header, e.g. results/cartpole/dqn/sb3-seeds.csv."""

    def __init__(self, path):
        self.path = pathlib.Path(path)
        if not self.path.exists():
            raise ClaimError(f"no file {rel(self.path)}")
        self.rows = list(csv.DictReader(open(self.path)))

    def col(self, name, /, **where):
        out = []
        for r in self.rows:
            if all(str(r.get(k)) == str(v) for k, v in where.items()):
                out.append(_num(r[name]))
        if not out:
            raise ClaimError(f"{rel(self.path)}: no rows for column {name!r} where {where}")
        return out

    def median(self, name, /, **where):
        return quantile(sorted(self.col(name, **where)), 0.5)

    def count(self, **where):
        """The rows whose columns equal `where` (a verdict's count: `count(verdict='slower')`)."""
        return sum(all(str(r.get(k)) == str(v) for k, v in where.items()) for r in self.rows)

    def min(self, name, /, **where):
        return min(self.col(name, **where))

    def max(self, name, /, **where):
        return max(self.col(name, **where))


class MdTable:
    """The first table of a committed Markdown file that a script generated (results/figure4's
    smoothness.md, whose inputs are no longer committed): its rows by their first cell."""

    def __init__(self, path):
        self.path = pathlib.Path(path)
        if not self.path.exists():
            raise ClaimError(f"no file {rel(self.path)}")
        lines = self.path.read_text().split("\n")
        start = next(i for i, l in enumerate(lines) if l.startswith("|"))
        rows = []
        for l in lines[start:]:
            if not l.startswith("|"):
                break
            rows.append(l)
        self.lines = rows
        self.header = _cells(rows[0])
        self.rows = {(_cells(r)[0]): _cells(r) for r in rows[2:]}

    def text(self):
        return "\n".join(self.lines)

    def cell(self, row, column, i=0):
        """The i-th number in a cell ("6.9 (6.3–8.5)": 0 is 6.9, 1 is 6.3)."""
        if row not in self.rows:
            raise ClaimError(f"{rel(self.path)} has no row {row!r}")
        col = next((j for j, h in enumerate(self.header) if h.startswith(column)), None)
        if col is None:
            raise ClaimError(f"{rel(self.path)} has no column {column!r}")
        nums = re.findall(r"-?\d+(?:\.\d+)?", self.rows[row][col].replace("−", "-"))
        return float(nums[i])


def _dig(d, path):
    for part in path.split("."):
        if not isinstance(d, dict) or part not in d:
            return None
        d = d[part]
    return d


# ---------------------------------------------------------------------------------------------
# Helpers for expressions


class About:
    def __init__(self, x, rel):
        self.x, self.rel = x, rel

    def __repr__(self):
        return f"about {self.x:g} (±{self.rel:.0%})"


def about(x, rel=0.1):
    return About(x, rel)


def pct(x):
    return 100.0 * x


def exact_mw_p(xs, ys):
    """src/stats.rs's exact two-sided Mann-Whitney p (the permutation distribution of the rank
    sum, ties included, in doubled midranks): P(|R1 - E R1| >= |r1 - E R1|)."""
    pooled = sorted([(x, 0) for x in xs] + [(y, 1) for y in ys], key=lambda t: t[0])
    doubled = [0] * len(pooled)
    i = 0
    while i < len(pooled):
        j = i
        while j < len(pooled) and pooled[j][0] == pooled[i][0]:
            j += 1
        for k in range(i, j):
            doubled[k] = i + 1 + j  # 2 x the midrank of ranks i+1..j
        i = j
    n1 = len(xs)
    r1 = sum(d for d, (_, g) in zip(doubled, pooled) if g == 0)
    ways = [dict() for _ in range(n1 + 1)]
    ways[0][0] = 1
    for d in doubled:
        for k in range(n1, 0, -1):
            for s0, w in list(ways[k - 1].items()):
                ways[k][s0 + d] = ways[k].get(s0 + d, 0) + w
    expected = n1 * (len(pooled) + 1)
    dev = abs(r1 - expected)
    total = sum(ways[n1].values())
    return sum(w for s0, w in ways[n1].items() if abs(s0 - expected) >= dev) / total


def upper_bound_share(successes, n, level=0.95):
    """The exact one-sided (Clopper-Pearson) upper bound on a success probability."""
    if successes >= n:
        return 1.0
    lo, hi = 0.0, 1.0
    for _ in range(200):
        mid = (lo + hi) / 2
        # P(X <= successes | p = mid)
        cdf = sum(math.comb(n, i) * mid ** i * (1 - mid) ** (n - i) for i in range(successes + 1)) \
            if n <= 2000 else _binom_cdf_big(successes, n, mid)
        if cdf > 1 - level:
            lo = mid
        else:
            hi = mid
    return (lo + hi) / 2


def _binom_cdf_big(k, n, p):
    total = 0.0
    for i in range(k + 1):
        total += math.exp(math.lgamma(n + 1) - math.lgamma(i + 1) - math.lgamma(n - i + 1)
                          + i * math.log(p) + (n - i) * math.log1p(-p))
    return total


EXECUTION = {"wall_ns_to_first_success", "group_lanes", "wall_ns"}


def rows_differ(a, b, where=lambda r: True, ignore=()):
    """How many of `a`'s runs (those `where` keeps) differ from the same variant and seed in `b`, in
    every column but the execution ones (wall clock, lane width); and how many were compared."""
    a._load()
    b._load()
    # The columns both have (studies of other environments add their own evaluation columns).
    shared = [c for c in a.header if c in b.index and c not in EXECUTION and c not in ignore]
    pairs = [(a.index[c], b.index[c]) for c in shared]
    seed = a.index["seed"]
    index = {(r[0], r[b.index["seed"]]): r for r in b.tuples()}
    differ = compared = 0
    for r in a.tuples():
        if not where(dict(zip(a.header, r))):
            continue
        other = index.get((r[0], r[seed]))
        compared += 1
        if other is None or any(r[i] != other[j] for i, j in pairs):
            differ += 1
    return differ, compared


def model_meta(path, key):
    """A value of a committed model file's safetensors metadata ("eval.mean_return",
    "architecture"): the header is JSON after an 8-byte length."""
    import struct
    full = ROOT / path
    data = full.read_bytes()
    n = struct.unpack("<Q", data[:8])[0]
    meta = json.loads(data[8:8 + n]).get("__metadata__", {})
    head, _, rest = key.partition(".")
    if head not in meta:
        raise ClaimError(f"{path} has no metadata {head!r}")
    value = meta[head]
    if rest:
        value = _dig(json.loads(value), rest)
    return value


def paper_says(text):
    """A number quoted from the paper rather than measured: the number `text` states when the
    paper (docs/paper/, the copy the repository keeps) contains the text, else None (which agrees
    with nothing). `62.3%<!--=paper_says('62.3%')-->`."""
    paper = (ROOT / "docs" / "paper" / "finite-time-q-learning.md").read_text()
    if " ".join(text.split()) not in " ".join(paper.split()):
        return None
    t = TOKEN_AT_END.search(text.strip())
    return parse_token(t.group())[0] if t else None


HELPERS = {
    "about": about, "pct": pct, "inf": INF, "INF": INF, "math": math, "statistics": statistics,
    "quantile": quantile, "p_better": p_better, "upper_bound_share": upper_bound_share,
    "json": json, "exact_mw_p": exact_mw_p, "model_meta": model_meta, "rows_differ": rows_differ,
    "paper_says": paper_says, "Study": None, "Table": None,
}


def _printed(fn, *args):
    """What `fn(*args)` prints, as text (the scripts' tables are printed)."""
    import contextlib
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        fn(*args)
    return out.getvalue().rstrip("\n")


def gen_claims_table(study, pairs, metric="A"):
    """The speed-claim table of docs/findings.md, as scripts/claims.py prints it."""
    import claims
    return _printed(claims.print_table, study.rows, pairs, metric)


HELPERS["claims_table"] = gen_claims_table


def findings_table(path="results/findings.toml"):
    """README's findings table from the findings file (scripts/verdicts.py)."""
    import verdicts
    return verdicts.findings_table(path)


def verdict(*args, **kwargs):
    """A verdict's words from a study's tests (scripts/verdicts.py's `verdict`)."""
    import verdicts
    return verdicts.verdict(*args, **kwargs)


def verdict_of(*args, **kwargs):
    """A verdict's words from a table of tests (scripts/verdicts.py's `verdict_of`)."""
    import verdicts
    return verdicts.verdict_of(*args, **kwargs)


def interleaved_table(path, base, column="rate"):
    """scripts/interleaved.py's summary of an interleaved benchmark (path from the repository)."""
    import interleaved
    return interleaved.table(ROOT / path, base, column)


HELPERS.update(findings_table=findings_table, verdict=verdict, verdict_of=verdict_of,
               interleaved_table=interleaved_table)


def table2_tests(study):
    """scripts/table2.py's comparisons of a Table 2 study: {(first, second, column): (P(better),
    p, Holm p)}, each family as that script prints it."""
    import table2
    return table2.tested(study.folder)


def _cells(line):
    """A Markdown table row's cells, `\\|` kept inside a cell."""
    parts = re.split(r"(?<!\\)\|", line.strip())
    return [c.strip() for c in parts[1:-1]]


def report_table(study, heading, columns, where=None):
    """Columns of the first table after `heading` in the study's report (the `.md` ftql wrote,
    from the same statistics as its tidy csv), as a Markdown table. `columns` names the report's
    column headers, or (header, new header) pairs; `where` keeps the rows whose first cell it
    accepts."""
    reports = [f for f in study.folder.glob("*.md") if f.name not in ("README.md", "table.md")]
    if len(reports) != 1:
        raise ClaimError(f"{rel(study.folder)}: expected one report .md, found {len(reports)}")
    lines = reports[0].read_text().split("\n")
    try:
        at = next(i for i, l in enumerate(lines) if l.strip() == heading)
    except StopIteration:
        raise ClaimError(f"{rel(reports[0])} has no heading {heading!r}")
    start = next(i for i in range(at, len(lines)) if lines[i].startswith("|"))
    rows = []
    for l in lines[start:]:
        if not l.startswith("|"):
            break
        rows.append(_cells(l))
    header, body = rows[0], rows[2:]
    pick = [(c, c) if isinstance(c, str) else c for c in columns]
    for c, _ in pick:
        if c not in header:
            raise ClaimError(f"{rel(reports[0])}: no column {c!r} under {heading!r}")
    idx = [header.index(c) for c, _ in pick]
    out = ["| " + " | ".join(new for _, new in pick) + " |", "|" + "---|" * len(pick)]
    for r in body:
        if where is None or where(r[0].replace("\\|", "|")):
            out.append("| " + " | ".join(r[i] for i in idx) + " |")
    return "\n".join(out)


def _episodes(x):
    return "never" if x == INF else (f"{x:.0f}" if x == int(x) else f"{x:g}")


def _share(x):
    return "never" if x == INF else f"{100 * x:.1f}%"


def metric_table(study, metrics, sep=" · "):
    """Every variant of a study, per metric its median [IQR], its share of runs that never got
    there, and the report's P(better) and Holm p against the variant's baseline: the "Every
    variant" tables of the Mountain Car robustness studies. `metrics` are names from A, B, C,
    re_success, after_change; shares (C, after_change) print as percentages."""
    head = ["variant"]
    for m in metrics:
        head += [f"{m} median [IQR]", f"{m} never", "P(better)", "Holm p"]
    out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for v in study.variants:
        cells = [v.replace(" | ", sep)]
        for m in metrics:
            f = _share if m in HIGHER else _episodes
            cells.append(f"{f(study.median(v, m))} [{f(study.q(v, m, 0.25))}–{f(study.q(v, m, 0.75))}]")
            cells.append(f"{100 * study.share_never(v, m):.1f}%")
            pb = study.tidy.get((v, m, "prob_better_than_baseline"))
            holm = study.tidy.get((v, m, "mann_whitney_p_holm"))
            cells.append("–" if pb is None else f"{pb:.3f}")
            cells.append("–" if holm is None else (f"{holm:.1e}" if holm < 0.001 else f"{holm:.3f}"))
        out.append("| " + " | ".join(cells) + " |")
    return "\n".join(out)


def ambiguity_summary(study):
    """The ambiguity study's FTQL-against-QL comparisons of A pooled by exploration, reference,
    target and the sign of eta (over k, Q initialisation and goal reward): the mean share of runs
    that never reach the top, the mean P(better), and how many are Holm-significant better and
    worse. A variant's name is `EXPLORATION | Q | GOAL | k=K TARGET REFERENCE etaSIGN`; the
    constant-0.8 rows, where no learner ever succeeds, are merged into one."""
    groups = {}
    for v in study.variants:
        exploration, _q, _goal, reading = v.split(" | ")
        m = re.match(r"k=\S+ (\w+) (\w+) eta([+-])$", reading)
        if not m:
            continue
        target, reference, sign = m.groups()
        key = ((exploration, "any", "any", "any") if exploration == "eps 0.8 constant"
               else (exploration, reference, target, sign))
        groups.setdefault(key, []).append(v)
    order = {"eps 0.2 constant": 0, "eps 0.8 constant": 1, "eps 0.8 linear": 2}
    out = ["| exploration | reference | target | η | never reach the top (mean share) | "
           "P(FTQL sooner) mean | Holm-significant better / worse |", "|---|---|---|---|---|---|---|"]
    for key in sorted(groups, key=lambda k: (order[k[0]], k[1], k[2], k[3])):
        vs = groups[key]
        never = sum(study.share_never(v) for v in vs) / len(vs)
        pb = sum(study.stat(v, "A", "prob_better_than_baseline") for v in vs) / len(vs)
        better = sum(1 for v in vs if study.holm(v) < 0.05 and study.stat(v, "A", "prob_better_than_baseline") > 0.5)
        worse = sum(1 for v in vs if study.holm(v) < 0.05 and study.stat(v, "A", "prob_better_than_baseline") < 0.5)
        qls = [study.share_never(v.rsplit(" | ", 1)[0] + " | QL") for v in vs]
        exploration = key[0].replace("eps ", "ε ")
        sign = {"+": "+", "-": "−"}.get(key[3], key[3])
        never_cell = f"{100 * never:.0f}%" + (" (QL too)" if min(qls) == 1 else "")
        out.append(f"| {exploration} | {key[1]} | {key[2]} | {sign} | {never_cell} | {pb:.3f} | "
                   f"{better} / {worse} |")
    return "\n".join(out)


def table2_md(study):
    """scripts/table2.py's whole output for a Table 2 study: its table.md."""
    import table2
    return _printed(table2.main, study.folder)


def _n(x, pct=False):
    if x == INF:
        return "never"
    if pct:
        return f"{100 * x:.0f}"
    return (f"{x:.0f}" if x == int(x) else f"{x:.1f}").replace("-", "−")


def _range(xs, pct=False):
    lo, hi = min(xs), max(xs)
    if pct:
        return f"{_n(lo, True)}–{_n(hi, True)}%"
    return f"{_n(lo)} to {_n(hi)}" if lo < 0 or hi < 0 else f"{_n(lo)}–{_n(hi)}"


def sb3_table(ours, sb3, title):
    """ftql's zoo DQN beside SB3's: median (range) and the three checks of scripts/compare_sb3.py
    (first success within its WITHIN; greedy return and success at least SB3's median minus its
    spread, the sample standard deviation over SB3's seeds)."""
    rows = [f"| {title}, median (range) | ftql | SB3 | check |", "|---|---|---|---|"]
    for (k, label, pc), (_, fm, sm, term, holds) in zip(compare_sb3.METRICS,
                                                       compare_sb3.checks(ours.rows, sb3.rows)):
        f, s = ours.col(k), sb3.col(k)
        unit = "%" if pc else ""
        verdict = "holds" if holds else "does not hold"
        if k == "first_success_episode":
            check = f"within {100 * compare_sb3.WITHIN:.0f}%: {100 * term:.1f}% apart, {verdict}"
        else:
            check = f"at least {_n(sm, pc)}{unit} − {_n(term, pc)}{unit}: {verdict}"
        rows.append(f"| {label} | {_n(fm, pc)}{unit} ({_range(f, pc)}) | "
                    f"{_n(sm, pc)}{unit} ({_range(s, pc)}) | {check} |")
    return "\n".join(rows)


def _p(p):
    return f"{p:.0e}".replace("e-0", "e-") if p < 0.001 else f"{p:.2g}"


def change_table(study, title, changes, readings, means=False):
    """Re-success after each change: per reading (its FTQL variant against the QL with the same
    settings), the verdict on re-success with P(better) and the Holm p of the study's report
    (every comparison of re-success in the study one family); with `means`, the mean re-success
    of both first (for tasks where the medians are one or two windows)."""
    rows = [f"| {title} | " + " | ".join(label for _, label in changes) + " |",
            "|---|" + "---|" * len(changes)]
    for reading, variant, baseline in readings:
        cells = []
        for change, _ in changes:
            v, b = f"{change} | {variant}", f"{change} | {baseline}"
            pb = study.pb(v, b, "re_success")
            holm = study.holm(v, "re_success")
            words = ("no difference detected" if holm >= 0.05 else
                     "sooner" if pb > 0.5 else "later")
            mean = (f"{study.mean(v, 're_success'):.1f} vs {study.mean(b, 're_success'):.1f}, "
                    if means else "")
            cells.append(f"{words}: {mean}P(better) {pb:.3f}, p {_p(holm)}")
        rows.append(f"| {reading} | " + " | ".join(cells) + " |")
    return "\n".join(rows)


def models_table(check):
    """results/models: `scripts/sb3_export_check.py`'s table, from its sb3-check.csv and the
    model files' own metadata (the training run's evaluation)."""
    out = ["| model | training's evaluation (in the file) | `ftql eval` = training's evaluation | "
           "safetensors numpy / torch | SB3 actions = ftql's | max abs Q difference | "
           "SB3 `evaluate_policy` (100 ep.) |", "| --- | --- | --- | --- | --- | --- | --- |"]
    for r in check.rows:
        path = str((check.path.parent / r["model"]).resolve().relative_to(ROOT))
        ev = json.loads(model_meta(path, "eval"))
        out.append(
            f"| `{r['model']}` ({r['architecture']}) | {ev['episodes']} episodes, mean return "
            f"{ev['mean_return']:.2f}, success rate {100 * ev['success_rate']:.1f}% | "
            f"{'yes' if r['eval_same'] == '1' else 'NO'} | {'yes' if r['safetensors_open'] == '1' else 'NO'} | "
            f"{r['actions_agree']} of {r['observations']} | {float(r['max_abs_q_diff']):.2e} | "
            f"{float(r['sb3_mean_return']):.1f} ± {float(r['sb3_std_return']):.1f} |")
    return "\n".join(out)


def gallery_table(episodes):
    """docs/gallery.md: `scripts/gallery.sh`'s episodes.csv, each task's picture beside what its
    episode did and how often its policy succeeds."""
    out = ["| task | the first greedy episode | policy | its greedy success rate (100 episodes) |",
           "| --- | --- | --- | --- |"]
    for r in episodes.rows:
        policy = f"`{r['policy']}`"
        out.append(f"| {r['task']}<br>![{r['task']}](gallery/{r['task']}.gif) | {r['steps']} steps, "
                   f"return {float(r['return']):g}, {r['ending']}, {r['success']} | {policy} | {float(r['success_rate']):g}% |")
    return "\n".join(out)


def stage_table(study, rows, columns):
    """A tuning stage's table: `rows` are (label, variant) pairs, `columns` names from
    COLUMNS_OF_A_STAGE below; a run that never succeeds prints "never"."""
    fs = "first_success_episode"

    def by_seed(v, col, fmt):
        rs = sorted(zip(study.column(v, "seed"), study.column(v, col)), key=lambda t: int(t[0]))
        cells = [fmt(_num(c)) for _, c in rs]
        return "never" if all(c == "never" for c in cells) else ", ".join(cells)

    first = lambda x: "never" if x == INF else f"{x:g}"
    pct0 = lambda x: f"{100 * x:.0f}%"
    make = {
        "reached": ("runs that reached the top", lambda v: f"{study.ever(v, fs)} / {study.n(v)}"),
        "greedy": ("greedy success, median", lambda v: pct0(study.median(v, "eval_success_rate"))),
        "first": ("first success, median", lambda v: first(study.median(v, fs))),
        "first_seeds": ("first success (by seed)", lambda v: by_seed(v, fs, first)),
        "greedy_seeds": ("greedy success (by seed)", lambda v: by_seed(v, "eval_success_rate", pct0)),
        "first_iqr": ("first success, median [IQR]", lambda v: f"{first(study.median(v, fs))} "
                      f"[{first(study.q(v, fs, 0.25))}–{first(study.q(v, fs, 0.75))}]"),
        "steps": ("steps to it, median", lambda v: f"{study.median(v, 'steps_to_first_success'):,g}"),
        "greedy_mean": ("greedy success, median (mean)", lambda v: f"{pct0(study.median(v, 'eval_success_rate'))} "
                        f"({100 * study.mean(v, 'eval_success_rate'):.1f}%)"),
    }
    out = ["| setting | " + " | ".join(make[c][0] for c in columns) + " |",
           "|---|" + "---|" * len(columns)]
    for label, v in rows:
        out.append(f"| {label} | " + " | ".join(make[c][1](v) for c in columns) + " |")
    return "\n".join(out)


HELPERS.update(SB3_WITHIN=compare_sb3.WITHIN, stage_table=stage_table, models_table=models_table,
               gallery_table=gallery_table,
               ambiguity_summary=ambiguity_summary, report_table=report_table,
               metric_table=metric_table, table2_tests=table2_tests, table2_md=table2_md,
               sb3_table=sb3_table, change_table=change_table)

# ---------------------------------------------------------------------------------------------
# The text


class ClaimError(Exception):
    pass


def disk_cached(what, files, compute):
    """`compute()`'s text, kept in target/claims-cache under a key made of `what`, this checker's
    code (and the scripts it calls) and the size and time of `files`: the tests check changed
    copies of a text many times over the same data."""
    key = hashlib.sha256(what.encode())
    for src in (__file__, ROOT / "scripts" / "claims.py", ROOT / "scripts" / "table2.py",
                ROOT / "scripts" / "verdicts.py", ROOT / "results" / "findings.toml"):
        key.update(pathlib.Path(src).read_bytes())
    for f in sorted(files):
        st = f.stat()
        key.update(f"{f}:{st.st_size}:{st.st_mtime_ns}".encode())
    cache = ROOT / "target" / "claims-cache" / key.hexdigest()
    if cache.exists():
        return cache.read_text()
    value = compute()
    cache.parent.mkdir(parents=True, exist_ok=True)
    tmp = cache.with_suffix(f".{os.getpid()}")
    tmp.write_text(value)
    os.replace(tmp, cache)
    return value


def rel(p):
    try:
        return str(pathlib.Path(p).resolve().relative_to(ROOT))
    except ValueError:
        return str(p)


SUPER = str.maketrans("⁰¹²³⁴⁵⁶⁷⁸⁹⁻⁺", "0123456789-+")
NUMBER = (r"[+−-]?(?:\d{1,3}(?:,\d{3})+|\d+)(?:\.\d+)?(?:[eE][−-]?\d+)?"
          r"(?: ?× ?10(?:[⁻⁺]?[⁰¹²³⁴⁵⁶⁷⁸⁹]+|\^[−-]?\d+))?%?")
# Numbers written as words (docs/statistics.md, "Stated numbers"): "twelve variants", "a hundred
# times", "four tenths", "two dozen runs", "half". "One" is left out: it is a pronoun as often as
# a count ("the one faster workload"); vague plurals ("hundreds of") are no numbers.
UNITS = {w: i for i, w in enumerate(
    "zero one two three four five six seven eight nine ten eleven twelve thirteen fourteen fifteen "
    "sixteen seventeen eighteen nineteen".split())}
TENS = {w: 10 * (i + 2) for i, w in enumerate("twenty thirty forty fifty sixty seventy eighty ninety".split())}
SCALES = {"hundred": 100, "thousand": 1000, "million": 10 ** 6, "billion": 10 ** 9, "dozen": 12}
_UNIT = r"(?:" + "|".join(sorted(UNITS, key=len, reverse=True)) + r")"
_TEN = r"(?:" + "|".join(TENS) + r")(?:-" + _UNIT + r")?"
_BASE = r"(?:" + _TEN + r"|" + _UNIT + r"|an?)"
WORD_NUMBER = (r"(?<![\w-])(?:" + _BASE + r"(?: (?:hundred|thousand|million|billion|dozen))?(?: tenths?)?"
               r"|half|a half)(?![\w-])")
WORD_RE = re.compile(WORD_NUMBER, re.I)


def word_value(text):
    """(value, unit) of a number written in words, or None ("one", "a" alone are no numbers)."""
    t = text.lower().split()
    if t in (["half"], ["a", "half"]):
        return 0.5, 0.05
    tenths = t[-1] in ("tenth", "tenths")
    if tenths:
        t = t[:-1]
    scale = SCALES.get(t[-1], 1) if t else 1
    if scale != 1:
        t = t[:-1]
    if not t:
        return None
    w = t[0]
    if w in ("a", "an"):
        base = 1
    elif "-" in w:
        a, b = w.split("-", 1)
        base = TENS[a] + UNITS[b]
    elif w in TENS:
        base = TENS[w]
    else:
        base = UNITS[w]
    if scale == 1 and not tenths and base in (0, 1):
        return None
    if scale == 1 and not tenths and w in ("a", "an"):
        return None
    value = base * scale / (10 if tenths else 1)
    return value, 0.1 if tenths else 1.0


TOKEN_AT_END = re.compile(r"(?:[+−-]?never|" + NUMBER + r"×?|" + WORD_NUMBER + r")$", re.I)
CHECK = re.compile(r"<!--=(.*?)-->", re.S)
GEN = re.compile(r"^<!--gen (.*?)-->\n(.*?)^<!--/gen-->$", re.S | re.M)
# Words computed in place, a verdict in a sentence or a cell: <!--say EXPR-->text<!--/say-->.
SAY = re.compile(r"<!--say (.*?)-->(.*?)<!--/say-->", re.S)
ALIASES = re.compile(r"<!--claims (.*?)-->", re.S)
FINDINGS = re.compile(r"<!--findings-->(.*?)<!--/findings-->", re.S)
LINK = re.compile(r"\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)")


def parse_token(tok):
    """(value, unit of the last printed digit) of a printed number; 'never' is inf."""
    if re.fullmatch(WORD_NUMBER, tok, re.I):
        wv = word_value(tok)
        if wv is not None:
            return wv
    t = tok.replace("−", "-").replace(",", "")
    if t.endswith("never"):
        return (-INF if t.startswith("-") else INF), 0.0
    t = t.rstrip("%×")
    exp = 0
    m = re.match(r"^(.*?) ?× ?10(?:\^(-?\d+)|([⁻⁺]?[⁰¹²³⁴⁵⁶⁷⁸⁹]+))$", t)
    if m:
        t = m.group(1)
        exp = int(m.group(2) if m.group(2) is not None else m.group(3).translate(SUPER))
    m = re.match(r"^(.*?)[eE](-?\d+)$", t)
    if m:
        t, exp = m.group(1), exp + int(m.group(2))
    decimals = len(t.split(".")[1]) if "." in t else 0
    return float(t) * 10.0 ** exp, 10.0 ** (exp - decimals)


def agrees(stated, unit, computed):
    if isinstance(computed, bool):
        return computed
    if isinstance(computed, About):
        return abs(stated - computed.x) <= computed.rel * abs(computed.x) + unit / 2
    if isinstance(computed, (list, tuple, set, frozenset)):
        return any(agrees(stated, unit, c) for c in computed)
    if computed is None:
        return False
    computed = float(computed)
    if math.isinf(stated) or math.isinf(computed):
        return stated == computed
    return abs(stated - computed) <= unit / 2 * (1 + 1e-9) + 1e-12 * abs(computed)


def literals(expr):
    """The number literals of a Python expression (the bounds a condition compares with)."""
    import ast
    try:
        tree = ast.parse(expr.replace("\\|", "|").strip(), mode="eval")
    except SyntaxError:
        return []
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)) \
                and not isinstance(node.value, bool):
            out.append(float(node.value))
        elif isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub) \
                and isinstance(node.operand, ast.Constant) and isinstance(node.operand.value, (int, float)):
            out.append(-float(node.operand.value))
    return out


P_BEFORE = re.compile(r"(?:\bp|Holm p|p value|p-value)\s*(?:=|<|≤|of|at most|below|is)?\s*$")


def sig_digits(tok):
    """The significant digits a printed number shows (0.0046: 2; 1: 1; 1830: 3 or 4 read as 4)."""
    t = tok.replace("−", "-").replace(",", "").lstrip("+-").rstrip("%×")
    t = re.split(r"[eE×]", t)[0].strip()
    digits = t.replace(".", "").lstrip("0")
    return max(1, len(digits))


def needs_sig(tok, before, stated):
    """Whether a number is read in significant digits: a p value, and any number below 1 in size
    (a share of 0.1% is then not 0.05%). docs/statistics.md, "Rounding"."""
    return stated != 0 and not math.isinf(stated) and (P_BEFORE.search(before) is not None
                                                        or abs(stated) < 1)


def agrees_sig(tok, stated, computed):
    """The computed value, rounded to the stated number's significant digits, is the stated one."""
    if isinstance(computed, (list, tuple, set, frozenset)):
        return any(agrees_sig(tok, stated, c) for c in computed)
    if isinstance(computed, About) or computed is None or isinstance(computed, bool):
        return True
    c = float(computed)
    if c == 0 or math.isinf(c):
        return c == stated
    # Half a unit of the stated digits at the computed value's own size: 0.096 prints as 0.1 to
    # one digit, 0.05 as 0.05, not 0.1.
    unit = 10.0 ** (math.floor(math.log10(abs(c))) - sig_digits(tok) + 1)
    return abs(c - stated) <= 0.5 * unit * (1 + 1e-9)


def show(computed):
    if isinstance(computed, float):
        return "never" if computed == INF else f"{computed:.6g}"
    if isinstance(computed, (set, frozenset)):
        return "one of {" + ", ".join(sorted(map(str, computed))) + "}"
    return repr(computed)


# Settings stated in prose, checked against the studies' configurations: (pattern, config paths).
SETTINGS = [
    (re.compile(r"(?<![\w*])k ?= ?(" + NUMBER + ")"), ["finite_time.k", "ft.k"]),
    (re.compile(r"(?<![\w*])r ?= ?(" + NUMBER + ")"), ["finite_time.r", "ft.r"]),
    (re.compile(r"R\\?\* ?= ?(" + NUMBER + ")"), ["finite_time.r_star", "ft.r_star"]),
    (re.compile(r"(?:gamma|γ)\s*=?\s*(" + NUMBER + ")"), ["gamma"]),
    (re.compile(r"(?<!PER )(?<!Adam )(?<!Adam's )(?<!/ )(?<![\w])(?:ε|epsilon|eps) ?=? ?(" + NUMBER + ")"), ["epsilon"]),
    (re.compile(r"(?<!PER )(?:α|alpha) ?=? ?(" + NUMBER + ")"), ["alpha"]),
    (re.compile(r"η ?= ?(" + NUMBER + ")"), ["finite_time.eta"]),
    (re.compile(r"(" + NUMBER + r") (?:seeds|learners per variant|runs per variant|seeds per variant|seeds a variant|seeds per row|seeds a row)"),
     ["@seeds"]),
    (re.compile(r"(" + NUMBER + r")-seed\b"), ["@seeds"]),
    (re.compile(r"[Ss]eeds (" + NUMBER + r") ?[–-]"), ["@base_seed"]),
    (re.compile(r"[Ss]eeds " + NUMBER + r" ?[–-] ?(" + NUMBER + r")"), ["@last_seed"]),
    # An episode count is a setting only in these forms; "in 120 episodes" is often a result.
    (re.compile(r"(" + NUMBER + r") (?:greedy |evaluation )?episodes (?:each|a run|per run|per learner)"),
     ["episodes", "eval_episodes"]),
    (re.compile(r"(?<!median )(?:of|over|for) (" + NUMBER + r") (?:training |greedy |evaluation )?episodes"),
     ["episodes", "eval_episodes"]),
    (re.compile(r"(" + NUMBER + r") (?:greedy|evaluation) episodes"), ["eval_episodes"]),
    (re.compile(r"(" + NUMBER + r")-episode (?:run|learner|budget)"), ["episodes"]),
    (re.compile(r"\blr (" + NUMBER + r")"), ["lr"]),
    (re.compile(r"\bsigma0 (" + NUMBER + r")"), ["noisy_sigma0"]),
    (re.compile(r"(?:train(?:s|ing)?|gradient steps?|updat(?:es|ing)) every (" + NUMBER + r")(?: environment)? steps"),
     ["train_freq"]),
    (re.compile(r"(" + NUMBER + r") gradient steps?\b(?! a second)"), ["gradient_steps"]),
    # The levels of docs/statistics.md, the same for every study.
    (re.compile(r"(?:(?:bounds?|intervals?|CI|coverage|level) at |DeLong |DeLong's |bootstrap )("
                + NUMBER.replace("%?", "%") + r")"), ["@level"]),
    (re.compile(r"(" + NUMBER + r")-step (?:time )?limit"), ["task.max_steps", "env.max_steps"]),
    (re.compile(r"(" + NUMBER + r") (?:bootstrap |DeLong |exact |one-sided |percentile-bootstrap )?"
                r"(?:(?:upper |lower |one-sided )?bounds?|intervals?|CI|confidence)"), ["@level"]),
    (re.compile(r"family-wise (" + NUMBER + r")"), ["@familywise"]),
    (re.compile(r"(?:above|below|contains|holds) (0\.5)(?![\d%])"), ["@half"]),
    (re.compile(r"(" + NUMBER + r")-episode window"), ["window"]),
]
LEVELS = {"@level": {95.0, 90.0}, "@familywise": {5.0}, "@half": {0.5}}


def _code_const(path, name):
    """A Rust constant's value, read from the source (`pub const NAME: T = 50;`)."""
    m = re.search(rf"const {name}: \w+ = ([0-9_]+);", (ROOT / path).read_text())
    if not m:
        raise ClaimError(f"{path} defines no constant {name}")
    return float(m.group(1).replace("_", ""))


def _sb3_checks():
    return float(len(compare_sb3.METRICS))


def _value_counts(doc, path):
    """How many values a setting takes in each of the file's studies (None without studies)."""
    return {float(len(st.cfgs(path))) for st in doc.studies} or None


def _study_setting(study, path):
    """The values a study's configuration gives a setting (`@seeds`, `@base_seed`, `@last_seed`
    from the study itself)."""
    if path in ("@seeds", "@base_seed", "@last_seed"):
        c = study.config
        if not c:
            return set()
        return {{"@seeds": c["seeds"], "@base_seed": c["base_seed"],
                 "@last_seed": c["base_seed"] + c["seeds"] - 1}[path]}
    return set(study.cfgs(path))


def _word_int(w):
    """A counted number in digits or as a word ("one" included: here it is a count)."""
    w = w.lower()
    return (float(UNITS.get(w, TENS.get(w, 0))), 1.0) if w.isalpha() else parse_token(w)


# Numbers that definitions in the code fix, stated in prose: checked against the code, the
# stated number (digits or words) the pattern's group.
_NW = r"(\d+|" + "|".join(sorted(list(UNITS) + list(TENS), key=len, reverse=True)) + r")"
DEFINITIONS = [
    (re.compile(r"(?i)\b" + _NW + r"\s+(?:successful\s+)?(?:windows\s+)?in\s+a\s+row"),
     lambda doc: _code_const("src/metrics.rs", "B_WINDOWS"), "the code defines"),
    (re.compile(r"(?i)\b" + _NW + r"\s+successful\s+windows"),
     lambda doc: _code_const("src/metrics.rs", "B_WINDOWS"), "the code defines"),
    (re.compile(r"(?i)\bB's " + _NW + r"\b"),
     lambda doc: _code_const("src/metrics.rs", "B_WINDOWS"), "the code defines"),
    (re.compile(r"(?i)\b" + _NW + r" points"),
     lambda doc: _code_const("src/learn/tabular/exact/tracker.rs", "CURVE_POINTS"), "the code defines"),
    (re.compile(r"(?i)\b(?:the|all|same)\s+" + _NW + r"\s+(?:checks|hold)"),
     lambda doc: _sb3_checks(), "the code defines"),
    # How many values a study's variants take: "three values of k", "two discounts".
    (re.compile(r"(?i)\b" + _NW + r"\s+values\s+of\s+k\b"),
     lambda doc: _value_counts(doc, "finite_time.k"), "the file's studies have"),
    (re.compile(r"(?i)\b" + _NW + r"\s+discounts\b"),
     lambda doc: _value_counts(doc, "gamma"), "the file's studies have"),
    # The thread counts an interleaved benchmark records (scripts/bench_interleaved.sh's columns).
    (re.compile(r"(?i)\b" + _NW + r" threads?\b"),
     lambda doc: {float(x) for x in re.findall(r"threads_(\d+)",
                                                (ROOT / "scripts/bench_interleaved.sh").read_text())},
     "the code defines"),
    (re.compile(r"(?i)\bto\s+" + _NW + r"(?:\s+significant)?\s+digits"),
     lambda doc: float(re.search(r'format!\("\{x:\.(\d)e\}"\)',
                                 (ROOT / "src/study/curves.rs").read_text()).group(1)) + 1,
     "the code defines"),
]
# What a text says about how a run was made, marked as a record inside a results README that is
# findings from top to bottom: its numbers are not counted as untied (docs/statistics.md).
RECORD = re.compile(r"<!--record-->(.*?)<!--/record-->", re.S)
# A number right after one of these words names something (Table 3, Algorithm 2, issue 23, Tables 2
# and 3, Zen 3), and so does one glued to letters or dots (v1, SB3, x86-64, 2.9.2).
NAMES = re.compile(r"(?:[Tt]ables?|Algorithms?|Figures?|Lemmas?|Remarks?|[Ii]ssues?|Sections?|§|"
                   r"[Cc]onditions?|[Ss]tages?|Python|SB3|versions?|[Pp]arts?|Theorem|Eq\.|"
                   r"[Cc]hapter|[Ss]tops?|[Ss]essions?|[Cc]olumns?|[Ll]evels?|rows?|[Ss]teps? of|"
                   r"ranks?|[Ll]ines?|[Ss]eeds?|Zen)"
                   r"\s+(?:\d+(?:\.\d+)?(?:, | and | or |–| to ))*$")


def number_spans(text):
    """(start, end) of every number in a stretch of text that is not part of a name."""
    out = []
    for m in re.finditer(NUMBER, text):
        s, e = m.start(), m.end()
        before, after = text[max(0, s - 1):s], text[e:e + 2]
        if before and (before.isalnum() or before in "_./*\\§^"):
            continue
        if before == "-" and s >= 2 and text[s - 2].isalnum():
            continue  # x86-64
        if re.match(r"\.\d|[A-Za-z_]\d|[A-Za-z]{2}\d", text[e:e + 3]):
            continue  # 2.9.2, 3x8
        if re.match(r"-\d\d-\d\d", text[e:e + 6]):
            continue  # a date, 2026-12-24
        if re.match(r"^\d+\.\d+$", m.group()) and before == "(" and after[:1] == ")":
            continue  # an equation, (3.3)
        if NAMES.search(text[max(0, s - 60):s]):
            continue
        out.append((s, e))
    return out


def mask(text, pattern, keep_newlines=True):
    """Blank out every match, keeping offsets and line numbers."""
    def blank(m):
        return "".join("\n" if c == "\n" else " " for c in m.group())
    return re.sub(pattern, blank, text)


class Doc:
    def __init__(self, path, text=None):
        self.path = pathlib.Path(path)
        self.text = self.path.read_text() if text is None else text
        self.errors, self.checked, self.untied = [], 0, []
        self.env = dict(HELPERS)
        self.env["Study"] = lambda p: Study.of(self.path.parent / p)
        self.env["Table"] = lambda p: Table(self.path.parent / p)
        self.studies = []
        for m in ALIASES.finditer(self.text):
            for binding in m.group(1).split():
                name, _, target = binding.partition("=")
                try:
                    obj = (Table(self.path.parent / target) if target.endswith(".csv") else
                           MdTable(self.path.parent / target) if target.endswith(".md") else
                           Study.of(self.path.parent / target))
                except ClaimError as e:
                    self.error(m.start(), str(e))
                    continue
                self.env[name] = obj
                if isinstance(obj, Study):
                    self.studies.append(obj)

    def line(self, offset):
        return self.text.count("\n", 0, offset) + 1

    def error(self, offset, msg):
        self.errors.append(f"{rel(self.path)}:{self.line(offset)}: {msg}")

    def evaluate(self, expr, offset):
        try:
            return eval(expr.replace("\\|", "|"), self.env), True
        except ClaimError as e:
            self.error(offset, str(e))
        except Exception as e:  # a broken expression is a failed check, named
            self.error(offset, f"cannot compute `{expr.strip()}`: {type(e).__name__}: {e}")
        return None, False

    def cached(self, expr, offset):
        """A generated block's text (see `disk_cached`), keyed by the data of the file's studies."""
        files = []
        for obj in self.env.values():
            if isinstance(obj, Study):
                files += [f for f in obj.folder.iterdir() if f.is_file()]
            elif isinstance(obj, Table):
                files.append(obj.path)
        failed = []

        def compute():
            value, ok = self.evaluate(expr, offset)
            if not ok:
                failed.append(True)
                raise ClaimError("")
            return str(value)
        try:
            return disk_cached(f"gen:{rel(self.path)}:{expr}", files, compute), True
        except ClaimError:
            return None, False

    def check(self, write=False):
        tied = []  # spans of text whose numbers are tied
        # generated blocks
        edits = []  # (start, end, text) of the blocks and words that --write replaces
        code = self.code_masked()
        for m in GEN.finditer(code):
            expr, body = self.text[m.start(1):m.end(1)], self.text[m.start(2):m.end(2)]
            value, ok = self.cached(expr, m.start())
            tied.append((m.start(), m.end()))
            self.checked += 1
            if not ok:
                continue
            want = str(value).rstrip("\n") + "\n"
            if body != want:
                if write:
                    edits.append((m.start(2), m.end(2), want))
                else:
                    got = body.splitlines()
                    exp = want.splitlines()
                    i = next((i for i, (a, b) in enumerate(zip(got, exp)) if a != b), min(len(got), len(exp)))
                    self.error(m.start(2) + sum(len(x) + 1 for x in got[:i]),
                               f"generated block differs: stated {got[i] if i < len(got) else '(nothing)'!r}, "
                               f"computed {exp[i] if i < len(exp) else '(nothing)'!r} "
                               f"(python3 scripts/check_claims.py --write puts the computed block in)")
        for m in SAY.finditer(code):
            expr, body = self.text[m.start(1):m.end(1)], self.text[m.start(2):m.end(2)]
            value, ok = self.cached(expr, m.start())
            tied.append((m.start(), m.end()))
            self.checked += 1
            if not ok:
                continue
            want = " ".join(str(value).split())
            if " ".join(body.split()) != want:
                if write:
                    edits.append((m.start(2), m.end(2), want))
                else:
                    self.error(m.start(2), f"stated words {' '.join(body.split())!r}, computed "
                               f"{want!r} (python3 scripts/check_claims.py --write puts them in)")
        new_text = self.text
        for start, end, want in sorted(edits, reverse=True):
            new_text = new_text[:start] + want + new_text[end:]
        if write and new_text != self.text:
            self.path.write_text(new_text)
            self.text = new_text
            return self.check(write=False)
        # checked numbers
        for m in CHECK.finditer(self.code_masked()):
            before = self.text[max(0, m.start() - 40):m.start()]
            t = TOKEN_AT_END.search(before)
            self.checked += 1
            if not t:
                self.error(m.start(), f"no number right before the check `{m.group(1).strip()}`")
                continue
            tok = t.group()
            tied.append((m.start() - len(tok), m.end()))
            value, ok = self.evaluate(self.text[m.start(1):m.end(1)], m.start())
            if not ok:
                continue
            expr = self.text[m.start(1):m.end(1)]
            if isinstance(value, str):
                good = value == tok
            elif isinstance(value, bool):
                # A condition ties a number only as its bound: `below 1e-200<!--=p < 1e-200-->`.
                # Any other number before a condition would pass whatever it said.
                stated, unit = parse_token(tok)
                if not any(agrees(stated, unit, b) for b in literals(expr)):
                    self.error(m.start(), f"stated {tok} before a condition that does not compare "
                               f"with it (`{expr.strip()}`): tie the number to its value, and put "
                               f"a condition in as `VALUE if CONDITION else None`")
                    continue
                good = value
            else:
                stated, unit = parse_token(tok)
                good = agrees(stated, unit, value)
                if good and needs_sig(tok, before[:len(before) - len(tok)], stated):
                    good = agrees_sig(tok, stated, value)
            if not good:
                self.error(m.start(), f"stated {tok}, computed {show(value)} (`{m.group(1).strip()}`)")
        # settings and untied numbers, in the findings
        regions = [(m.start(1), m.end(1)) for m in FINDINGS.finditer(self.text)]
        # A results README, or any hand-written results page (one that binds data), is findings
        # from top to bottom unless it marks them.
        if not regions and rel(self.path).startswith("results/") and (
                self.path.name == "README.md" or ALIASES.search(self.text) or GEN.search(self.text)):
            regions = [(0, len(self.text))]
        plain = self.plain_text()
        # A results README is about its committed runs from top to bottom: its settings are checked
        # everywhere in it, its untied numbers counted in its findings.
        whole = rel(self.path).startswith("results/") and self.path.name == "README.md"
        records = [(m.start(), m.end()) for m in RECORD.finditer(self.text)]
        covered = self.settings(plain, [(0, len(plain))] if whole else regions, tied + records)
        for lo, hi in regions:
            self.scan(plain, lo, hi, tied + records, covered)
        for s in self.studies:
            files = [f for f in s.folder.iterdir() if f.is_file()]
            report = disk_cached(f"consistency:{s.folder}", files, lambda: "\n".join(s.consistency()))
            for bad in filter(None, report.split("\n")):
                self.errors.append(f"{rel(self.path)}: {rel(s.folder)}'s report disagrees with its runs: {bad}")

    def code_masked(self):
        """The text with code blocks and spans blanked: a marker shown as an example is no check."""
        return mask(mask(self.text, r"(?ms)^```.*?^```"), r"`[^`]*`")

    def plain_text(self):
        """The text with what holds no stated number blanked: code, links' targets, comments."""
        t = self.text
        t = mask(t, r"(?ms)^```.*?^```")
        t = mask(t, r"<!--.*?-->")
        t = mask(t, r"`[^`]*`")
        t = mask(t, r"\]\([^)]*\)")
        t = mask(t, r"<[^>\n]*>")
        t = mask(t, r"https?://\S+")
        return t

    def settings(self, plain, regions, tied):
        """Checks every setting stated in `regions` against the file's studies; returns where
        the checked ones start."""
        covered = set()
        for (pattern, paths), (lo, hi) in ((sp, r) for sp in SETTINGS for r in regions):
            for m in pattern.finditer(plain, lo, hi):
                s = m.start(1)
                if any(a <= s < b for a, b in tied):
                    continue
                studies = self.named_studies(s) or self.studies
                allowed = set()
                for p in paths:
                    allowed |= set(LEVELS[p]) if p in LEVELS else \
                        set().union(*(_study_setting(st, p) for st in studies))
                if not allowed:
                    continue
                self.checked += 1
                stated, unit = parse_token(m.group(1))
                covered.add(s)
                if not agrees(stated, unit, [float(a) for a in allowed if isinstance(a, (int, float))]):
                    self.error(s, f"stated setting {m.group(0).strip()!r}: no study of this file has it "
                                  f"(they have {show(allowed)})")
        for (pattern, value, what), (lo, hi) in ((d, r) for d in DEFINITIONS for r in regions):
            for m in pattern.finditer(plain, lo, hi):
                s = m.start(1)
                if any(a <= s < b for a, b in tied):
                    continue
                self.checked += 1
                covered.add(s)
                stated, unit = _word_int(m.group(1))
                got = value(self)
                if not agrees(stated, unit, got):
                    self.error(s, f"stated {m.group(0).strip()!r}, but {what} {show(got)}")
        return covered

    def named_studies(self, offset):
        """The studies a sentence names through its ties: those whose names the checked
        expressions of its paragraph (or table row) use. Its settings are checked against them
        alone; a sentence with no tie falls back to every study the file binds."""
        t = self.text
        if t.rfind("\n", 0, offset) + 1 < len(t) and t[t.rfind("\n", 0, offset) + 1:].startswith("|"):
            lo, hi = t.rfind("\n", 0, offset) + 1, t.find("\n", offset)
        else:
            # A paragraph, or an item of a list or quote: a blank line, a quote's empty line or
            # the start of an item ends it.
            bound = re.compile(r"\n(?:>?[ \t]*\n|(?:> )?[ \t]*[-*] )")
            starts = [m.end() for m in bound.finditer(t, 0, offset)]
            lo = starts[-1] if starts else 0
            m = bound.search(t, offset)
            hi = m.start() if m else len(t)
        names = set()
        for m in CHECK.finditer(t, lo, hi):
            names |= set(re.findall(r"\b([A-Z][A-Z0-9]*)\.", m.group(1)))
        return [self.env[n] for n in sorted(names) if isinstance(self.env.get(n), Study)]

    def scan(self, plain, lo, hi, tied, covered):
        """Counts the numbers in plain[lo:hi] that nothing ties, digits and words."""
        words = [(m.start(), m.end()) for m in WORD_RE.finditer(plain[lo:hi])
                 if word_value(m.group()) is not None
                 and not NAMES.search(plain[lo:hi][max(0, m.start() - 60):m.start()])]
        for s, e in number_spans(plain[lo:hi]) + words:
            s, e = s + lo, e + lo
            if s in covered or any(a <= s < b for a, b in tied):
                continue
            self.untied.append((self.line(s), plain[s:e]))

    def links(self, tracked):
        for m in LINK.finditer(mask(self.text, r"(?ms)^```.*?^```")):
            target = m.group(1)
            if re.match(r"^[a-z]+:", target):
                continue
            if target.startswith("#"):
                self.checked += 1
                if target[1:] not in anchors(self.path, self.text):
                    self.error(m.start(), f"link {target}: this file has no heading with that anchor")
                continue
            path = target.split("#")[0]
            if not path:
                continue
            full = (self.path.parent / path).resolve()
            try:
                r = str(full.relative_to(ROOT))
            except ValueError:
                self.error(m.start(), f"link {target} leaves the repository")
                continue
            self.checked += 1
            anchor = target.partition("#")[2]
            if anchor and full.is_file() and full.suffix == ".md" and anchor not in anchors(full):
                self.error(m.start(), f"link {target}: {r} has no heading with the anchor #{anchor}")
            if full.is_dir():
                if not any(t.startswith(r.rstrip("/") + "/") for t in tracked) and r != ".":
                    self.error(m.start(), f"link {target}: no committed file under {r}/")
            elif r not in tracked:
                self.error(m.start(), f"link {target}: {r} is not a committed file")


def anchors(path, text=None):
    """The anchors GitHub makes for a Markdown file's headings: the text without HTML comments
    and code marks, lower case, punctuation dropped, spaces to hyphens, repeats numbered."""
    seen, out = {}, set()
    text = mask(path.read_text() if text is None else text, r"(?ms)^```.*?^```")
    for line in text.split("\n"):
        m = re.match(r"^#{1,6}\s+(.*)$", line)
        if not m:
            continue
        h = re.sub(r"<!--.*?-->", "", m.group(1)).strip().lower()
        h = re.sub(r"[^\w\- ]", "", h.replace("`", ""))
        slug = h.replace(" ", "-")
        n = seen.get(slug, 0)
        seen[slug] = n + 1
        out.add(slug if n == 0 else f"{slug}-{n}")
    return out


CITATION = re.compile(r"docs#([a-z0-9][a-z0-9-]*[a-z0-9])")


def citations(tracked):
    """Every `docs#SECTION` that a tracked source, test, script, study or text cites must be the
    anchor of a heading in docs/ (docs/reference/semantics.md: code cites the docs this way).
    Returns the failures as `file:line: ...`."""
    known = set()
    for f in sorted((ROOT / "docs").rglob("*.md")):
        known |= anchors(f)
    bad = []
    for f in sorted(tracked):
        if not re.search(r"\.(rs|py|pyi|md|toml|sh|c)$|^\.ci/run$", f):
            continue
        try:
            text = (ROOT / f).read_text()
        except (OSError, UnicodeDecodeError):
            continue
        for m in CITATION.finditer(text):
            if m.group(1) not in known:
                line = text.count("\n", 0, m.start()) + 1
                bad.append(f"{f}:{line}: docs#{m.group(1)} names no heading of docs/")
    return bad


def tracked_files():
    try:
        out = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, capture_output=True, check=True)
        return set(out.stdout.decode().split("\0")) - {""}
    except (OSError, subprocess.CalledProcessError):
        return {str(p.relative_to(ROOT)) for p in ROOT.rglob("*") if p.is_file()}


def documents():
    docs = [ROOT / "README.md"]
    docs += sorted((ROOT / "docs").rglob("*.md")) if (ROOT / "docs").is_dir() else []
    docs += sorted(p for p in (ROOT / "results").rglob("*.md"))
    return docs


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("files", nargs="*", help="check only these (default: README.md, docs/, results/)")
    ap.add_argument("--write", action="store_true", help="rewrite generated blocks from the data")
    ap.add_argument("--untied", action="store_true", help="list every untied number by file and line")
    ap.add_argument("--as", dest="as_", metavar="FILE=PATH", action="append", default=[],
                    help="check the text of PATH as if it stood at FILE (for tests)")
    a = ap.parse_args(argv)
    overrides = {}
    for spec in a.as_:
        name, sep, path = spec.partition("=")
        if not sep:
            ap.error(f"--as takes FILE=PATH, got {spec!r}")
        overrides[(ROOT / name).resolve()] = pathlib.Path(path)
    paths = [pathlib.Path(f).resolve() for f in a.files] if a.files else \
        ([] if overrides else documents())
    paths += [p for p in overrides if p not in paths]
    tracked = tracked_files()
    errors, checked, untied = [], 0, []
    for p in paths:
        if not p.exists() and p not in overrides:
            print(f"error: no file {p}", file=sys.stderr)
            return 2
        text = overrides[p].read_text() if p in overrides else None
        d = Doc(p, text)
        d.check(write=a.write and p not in overrides)
        d.links(tracked)
        errors += d.errors
        checked += d.checked
        untied += [(rel(p), line, tok) for line, tok in d.untied]
    if not a.files and not overrides:
        cited = citations(tracked)
        errors += cited
        checked += 1
    for e in errors:
        print(e)
    if a.untied:
        for f, line, tok in untied:
            print(f"untied: {f}:{line}: {tok}")
    elif untied:
        per_file = {}
        for f, _, _ in untied:
            per_file[f] = per_file.get(f, 0) + 1
        for f, c in sorted(per_file.items()):
            print(f"untied numbers in {f}'s findings: {c} (--untied lists them)")
    print(f"{len(errors)} disagreements; {checked} statements checked; "
          f"{len(untied)} numbers in the findings not tied to data")
    # An untied number in the findings fails as a disagreement does (docs/statistics.md).
    return 1 if errors or untied else 0


if __name__ == "__main__":
    sys.exit(main())
