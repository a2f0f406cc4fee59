#!/usr/bin/env python3
"""The speed of each CPU level's build, measured in one run (issue 22): `ftql bench` and
`ftql bench --deep` of every build, interleaved round by round so that the machine's noise falls on
all of them alike, medians over the rounds.

    scripts/build_levels.sh native v3 portable
    python3 scripts/bench_levels.py --rounds 5 --out results/builds.md

Builds: native target/release/ftql, v3 target/cpu-v3/release/ftql, portable
target/cpu-portable/release/ftql (those that exist). Writes a markdown table and, beside it, a CSV
(build, workload, median, samples) that loads with pandas. Standard library only.
"""

import argparse
import csv
import json
import os
import statistics
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BUILDS = [
    ("native", "target/release/ftql", "-C target-cpu=native"),
    ("x86-64-v3", "target/cpu-v3/release/ftql", "-C target-cpu=x86-64-v3"),
    ("portable x86-64", "target/cpu-portable/release/ftql", "-C target-cpu=x86-64"),
]
# (key in the JSON, what the table calls it, unit)
TABULAR = [
    ("scalar_env", "Mountain Car, scalar env", "M car-steps/s"),
    ("batch_env", "Mountain Car, batch (SIMD) env", "M car-steps/s"),
    ("scalar_learner", "Algorithm 1, scalar learner", "M learner-steps/s"),
    ("batch_learner", "Algorithm 1, batch learner", "M learner-steps/s"),
]
DEEP = [
    ("peak_gflops", "f32 FMA peak (1 core)", "GFLOP/s"),
    ("gemm_gflops", "matrix product (1 core)", "GFLOP/s"),
    ("train_steps_per_sec", "DQN gradient steps, zoo sizes (1 core)", "steps/s"),
    ("rainbow_train_steps_per_sec", "Rainbow gradient steps (1 core)", "steps/s"),
    ("zoo_env_steps_per_sec_all", "DQN zoo run, all cores", "env steps/s"),
]


def bench(binary, deep):
    args = [binary, "bench", "--json", "--reps", "1"] + (["--deep"] if deep else [])
    o = subprocess.run(args, capture_output=True, text=True)
    if o.returncode != 0:
        sys.exit(f"error: {' '.join(args)} failed ({o.returncode}): {o.stderr.strip()}")
    return json.loads(o.stdout)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--rounds", type=int, default=5, help="interleaved rounds (1..=100), default 5")
    ap.add_argument("--out", default="results/builds.md", help="markdown file (a .csv goes beside it)")
    ap.add_argument("--no-deep", action="store_true", help="skip `ftql bench --deep`")
    a = ap.parse_args()
    if not 1 <= a.rounds <= 100:
        print(f"error: invalid value {a.rounds} for --rounds: allowed range is 1..=100", file=sys.stderr)
        sys.exit(2)
    builds = [(n, os.path.join(ROOT, p), f) for n, p, f in BUILDS if os.access(os.path.join(ROOT, p), os.X_OK)]
    if not builds:
        print("error: no build found: run scripts/build_levels.sh native v3 portable", file=sys.stderr)
        sys.exit(2)
    samples = {(n, k): [] for n, _, _ in builds for k, _, _ in TABULAR + DEEP}
    machine = None
    t0 = time.time()
    for r in range(a.rounds):
        for deep in [False] + ([] if a.no_deep else [True]):
            # Each round in another order, so that no build always runs first.
            order = builds[r % len(builds):] + builds[:r % len(builds)]
            for name, binary, _ in order:
                print(f"round {r + 1}/{a.rounds}: {name} {'--deep' if deep else ''} "
                      f"({time.time() - t0:.0f} s)", file=sys.stderr)
                j = bench(binary, deep)
                if deep:
                    for k, _, _ in DEEP:
                        samples[(name, k)].append(j[k]["median"])
                else:
                    machine = machine or j["machine"]
                    for k, _, _ in TABULAR:
                        samples[(name, k)].append(j[k]["threads_1"])
    names = [n for n, _, _ in builds]
    rows = TABULAR + ([] if a.no_deep else DEEP)
    scale = {"M car-steps/s": 1e-6, "M learner-steps/s": 1e-6}
    lines = [
        "# Speed of each CPU level's build",
        "",
        f"`python3 scripts/bench_levels.py --rounds {a.rounds}` on {machine['cpu']}, {machine['cores']} cores "
        f"({', '.join(machine['target_features'])} in the native build), {time.strftime('%Y-%m-%d')}.",
        "Each round runs `ftql bench --json --reps 1` and `ftql bench --deep --json --reps 1` of every build,",
        "interleaved; medians over the rounds; 1 thread unless the row says all cores.",
        "",
        "| workload | unit | " + " | ".join(names) + " | " + " | ".join(f"{n} / native" for n in names[1:]) + " |",
        "|---|---|" + "---:|" * (2 * len(names) - 1),
    ]
    out_rows = []
    for k, label, unit in rows:
        med = [statistics.median(samples[(n, k)]) for n in names]
        s = scale.get(unit, 1.0)
        cells = [f"{m * s:.3g}" for m in med] + [f"{m / med[0]:.2f}" for m in med[1:]]
        lines.append(f"| {label} | {unit} | " + " | ".join(cells) + " |")
        for n, m in zip(names, med):
            out_rows.append([n, k, m, " ".join(f"{x:.6g}" for x in samples[(n, k)])])
    lines += ["", "Builds: " + "; ".join(f"{n}: `RUSTFLAGS=\"{f}\"`" for n, _, f in builds) + "."]
    os.makedirs(os.path.dirname(os.path.abspath(a.out)), exist_ok=True)
    with open(a.out + ".tmp", "w") as f:
        f.write("\n".join(lines) + "\n")
    os.replace(a.out + ".tmp", a.out)
    csv_path = os.path.splitext(a.out)[0] + ".csv"
    with open(csv_path + ".tmp", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["build", "workload", "median", "samples"])
        w.writerows(out_rows)
    os.replace(csv_path + ".tmp", csv_path)
    print("\n".join(lines))
    print(f"wrote {a.out} and {csv_path}", file=sys.stderr)


if __name__ == "__main__":
    main()
