#!/usr/bin/env python3
"""Every `ftql bench` workload by the measurement protocol of results/throughput.md: two builds'
wall clock as same-round ratios over interleaved rounds, each beside two deterministic figures of
each build, callgrind's instructions per step and llvm-mca's cycles per step.

    python3 scripts/zen3_protocol.py figures --bin before=BIN --bin after=BIN
        [--envs mountaincar ...] [--workloads batch-env ...] [--jobs 2] [--out results/zen3/protocol]
    python3 scripts/zen3_protocol.py report --bench BENCH.csv --base before [--out results/zen3/protocol]

`figures`: for every build, environment and workload, `BIN bench --only W --profile --reps 1
--threads 1 --warmup 0 --env E --json` runs under `valgrind --tool=callgrind --dump-instr=yes`,
counting inside the bench's workload function only (zen3_limit.py's `COLLECT`). From the counts:

* **instructions per step**: every instruction collected, over the steps the bench reports (car-
  steps or learner-steps);
* **the hot loop**: the hottest function's instructions executed in at least half of its passes,
  a pass being the count most of its instructions share (`zen3_tick.hot_loop`); its share of the
  instructions, and llvm-mca's (`-mcpu=znver3`) cycles per pass with the dependencies counted and
  its port bound, both per step (passes times cycles over steps). llvm-mca assumes every load hits
  L1 and reads the loop without its jumps, so the loop's cycles per step bound the workload's from
  below only as far as the loop's share covers it.

Writes OUT/figures.csv (one row per build, environment and workload; deterministic, so it does not
depend on the machine's load and may be made while other work runs) and OUT/mca/ (each loop and
its llvm-mca summary, bottleneck analysis and critical sequence).

`report`: joins OUT/figures.csv with an interleaved benchmark (scripts/bench_interleaved.sh's CSV:
round, env, build, workload, threads_1, threads_2) into OUT/protocol.csv and OUT/protocol.md: per
environment and workload, each build's median rate on 1 and 2 threads, the other builds'
same-round ratio to `--base` (median, least and most) with its verdict (faster or slower when
every round agrees, else no difference detected), and the two deterministic figures of each
build.
"""

import argparse
import concurrent.futures
import csv
import json
import os
import statistics
import subprocess
import sys
import tempfile

import zen3_limit
import zen3_tick

ENVS = ["mountaincar", "cartpole", "acrobot", "frozenlake", "frozenlake8x8", "cliffwalking",
        "cliffwalkingslippery", "taxi"]
WORKLOADS = ["scalar-env", "batch-env", "scalar-learner", "batch-learner"]


def measure(name, binary, env, workload, dis, out):
    """One row of figures.csv."""
    with tempfile.TemporaryDirectory() as tmp:
        cg = os.path.join(tmp, "cg")
        cmd = ["valgrind", "--tool=callgrind", "--dump-instr=yes", "--dump-line=no",
               f"--toggle-collect={zen3_limit.COLLECT}", f"--callgrind-out-file={cg}", binary,
               "bench", "--only", workload, "--profile", "--reps", "1", "--threads", "1",
               "--warmup", "0", "--env", env, "--json"]
        r = subprocess.run(cmd, capture_output=True, text=True)
        if r.returncode != 0:
            sys.exit(f"valgrind failed for {name} {env} {workload}:\n{r.stderr[-2000:]}")
        steps = json.loads(r.stdout)[workload.replace("-", "_")]["steps"]
        counts = {a: c["Ir"] for a, c in zen3_tick.read_callgrind(cg).items()}
    total = sum(counts.values())
    # With a thousandth of the hottest count as the floor, Taxi's batch env took a rare branch's
    # count for a pass; zen3_tick.hot_loop's default, a twentieth, does not.
    hot, passes, loop, region = zen3_tick.hot_loop(counts, dis)
    path = os.path.join(out, "mca", f"{name}-{env}-{workload}")
    m = zen3_tick.mca(region, "znver3", path)
    trim(path + ".mca.txt")
    per_step = passes / steps
    return {
        "build": name, "env": env, "workload": workload, "steps": steps,
        "instructions_per_step": round(total / steps, 3),
        "hot_function": hot.split("(")[0][:120],
        "loop_share": round(sum(counts[a] for a in loop) / total, 4),
        "loop_passes_per_step": round(per_step, 6),
        "mca_cycles_per_step": round(m["mca_cycles_per_pass"] * per_step, 4),
        "mca_port_bound_per_step": round(m["mca_block_rthroughput"] * per_step, 4),
        "mca_dependency_share": m["mca_dependency_share"],
        "mca_instructions": m["mca_instructions"],
    }


def trim(path):
    """Keeps llvm-mca's summary, bottleneck analysis and critical sequence, not its tables per
    instruction (a megabyte for Acrobot's loops)."""
    text = open(path).read()
    open(path, "w").write(text.split("\nInstruction Info:")[0].rstrip() + "\n")


def figures(a):
    builds = [b.split("=", 1) for b in a.bin]
    for name, path in builds:
        if not os.path.isfile(path):
            sys.exit(f"--bin {name}={path}: no such file")
    os.makedirs(os.path.join(a.out, "mca"), exist_ok=True)
    dis = {name: zen3_tick.disassemble(path) for name, path in builds}
    jobs = [(n, p, e, w) for n, p in builds for e in a.envs for w in a.workloads]
    rows = []
    with concurrent.futures.ThreadPoolExecutor(a.jobs) as pool:
        futs = [pool.submit(measure, n, p, e, w, dis[n], a.out) for n, p, e, w in jobs]
        for f, (n, _, e, w) in zip(futs, jobs):
            rows.append(f.result())
            print(f"{n} {e} {w}: {rows[-1]['instructions_per_step']} instructions/step, "
                  f"{rows[-1]['mca_cycles_per_step']} mca cycles/step", file=sys.stderr, flush=True)
    path = os.path.join(a.out, "figures.csv")
    tmp = path + ".partial"
    with open(tmp, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    os.replace(tmp, path)


def report(a):
    fig = {(r["build"], r["env"], r["workload"]): r
           for r in csv.DictReader(open(os.path.join(a.out, "figures.csv")))}
    bench = list(csv.DictReader(open(a.bench)))
    builds = list(dict.fromkeys(r["build"] for r in bench))
    if a.base not in builds:
        sys.exit(f"--base {a.base}: not a build of {a.bench} ({', '.join(builds)})")
    val = {(r["round"], r["env"], r["workload"], r["build"], t): float(r[t])
           for r in bench for t in ("threads_1", "threads_2")}
    rounds = sorted({r["round"] for r in bench}, key=int)
    keys = list(dict.fromkeys((r["env"], r["workload"].replace("_", "-")) for r in bench))
    rows = []
    for env, wl in keys:
        wk = wl.replace("-", "_")
        for b in builds:
            row = {"env": env, "workload": wl, "build": b, "rounds": len(rounds)}
            for t in ("threads_1", "threads_2"):
                rates = [val[(r, env, wk, b, t)] for r in rounds]
                row[f"{t}_median_per_s"] = round(statistics.median(rates))
                ratios = [val[(r, env, wk, b, t)] / val[(r, env, wk, a.base, t)] for r in rounds]
                row[f"{t}_ratio_median"] = round(statistics.median(ratios), 4)
                row[f"{t}_ratio_min"] = round(min(ratios), 4)
                row[f"{t}_ratio_max"] = round(max(ratios), 4)
            f = fig.get((b, env, wl), {})
            for k in ("instructions_per_step", "mca_cycles_per_step", "mca_port_bound_per_step",
                      "loop_share"):
                row[k] = f.get(k, "")
            if b != a.base:
                for t in ("threads_1", "threads_2"):
                    row[f"{t}_verdict"] = verdict(row[f"{t}_ratio_min"], row[f"{t}_ratio_max"])
            rows.append(row)
    with open(os.path.join(a.out, "protocol.csv"), "w", newline="") as fh:
        names = list(dict.fromkeys(k for r in rows for k in r))
        w = csv.DictWriter(fh, fieldnames=names, restval="")
        w.writeheader()
        w.writerows(rows)
    text = render(rows, a.base, len(rounds))
    with open(os.path.join(a.out, "protocol.md"), "w") as fh:
        fh.write(text + "\n")
    print(text)


def verdict(lo, hi):
    """A ratio's verdict from its range over the rounds: faster or slower only when every round
    agrees (results/zen3/learner.md's rule)."""
    return "faster" if lo > 1 else "slower" if hi < 1 else "no difference detected"


def render(rows, base, rounds):
    lines = [
        "| env | workload | build | M steps/s, 1 thread | / " + base + " | M steps/s, 2 threads | / "
        + base + " | instructions / step | llvm-mca cycles / step (port bound) | hot loop's share |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        def ratio(t):
            if r["build"] == base:
                return "1"
            lo, hi = r[t + "_ratio_min"], r[t + "_ratio_max"]
            return f"{r[t + '_ratio_median']:.2f} [{lo:.2f}–{hi:.2f}], {verdict(lo, hi)}"
        fig = (f"{float(r['instructions_per_step']):.1f} | {float(r['mca_cycles_per_step']):.2f} "
               f"({float(r['mca_port_bound_per_step']):.2f}) | {100 * float(r['loop_share']):.0f}%"
               if r["instructions_per_step"] != "" else "– | – | –")
        lines.append(f"| {r['env']} | {r['workload']} | {r['build']} | "
                     f"{r['threads_1_median_per_s'] / 1e6:.1f} | {ratio('threads_1')} | "
                     f"{r['threads_2_median_per_s'] / 1e6:.1f} | {ratio('threads_2')} | {fig} |")
    return "\n".join(lines)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    f = sub.add_parser("figures", help="callgrind and llvm-mca figures of each build")
    f.add_argument("--bin", action="append", required=True, metavar="NAME=PATH")
    f.add_argument("--envs", nargs="+", default=ENVS, choices=ENVS)
    f.add_argument("--workloads", nargs="+", default=WORKLOADS, choices=WORKLOADS)
    f.add_argument("--jobs", type=int, default=2)
    f.add_argument("--out", default="results/zen3/protocol")
    r = sub.add_parser("report", help="join the figures with an interleaved benchmark")
    r.add_argument("--bench", required=True)
    r.add_argument("--base", required=True)
    r.add_argument("--out", default="results/zen3/protocol")
    a = ap.parse_args()
    figures(a) if a.cmd == "figures" else report(a)


if __name__ == "__main__":
    main()
