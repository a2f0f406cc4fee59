#!/usr/bin/env python3
"""Every `ftql bench` workload by the measurement protocol of results/throughput.md: two builds'
wall clock as same-round ratios over interleaved rounds, each beside two deterministic figures of
each build, callgrind's instructions per step and llvm-mca's cycles per step.

    python3 scripts/zen3_protocol.py figures --bin before=BIN --bin after=BIN
        [--envs mountaincar ...] [--workloads batch-env ...] [--jobs 2] [--out results/zen3/protocol]
    python3 scripts/zen3_protocol.py report --bench BENCH.csv --base before [--out results/zen3/protocol]
    python3 scripts/zen3_protocol.py window [--out results/zen3/protocol] [--ticks results/zen3/tick]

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
import glob
import re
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
from zen3_learner_report import range_verdict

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
    write_csv(os.path.join(a.out, "figures.csv"), rows)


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
                    row[f"{t}_verdict"] = range_verdict(row[f"{t}_ratio_min"], row[f"{t}_ratio_max"])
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
            return f"{r[t + '_ratio_median']:.2f} [{lo:.2f}–{hi:.2f}], {range_verdict(lo, hi)}"
        fig = (f"{float(r['instructions_per_step']):.1f} | {float(r['mca_cycles_per_step']):.2f} "
               f"({float(r['mca_port_bound_per_step']):.2f}) | {100 * float(r['loop_share']):.0f}%"
               if r["instructions_per_step"] != "" else "– | – | –")
        lines.append(f"| {r['env']} | {r['workload']} | {r['build']} | "
                     f"{r['threads_1_median_per_s'] / 1e6:.1f} | {ratio('threads_1')} | "
                     f"{r['threads_2_median_per_s'] / 1e6:.1f} | {ratio('threads_2')} | {fig} |")
    return "\n".join(lines)


STALLS = {"RAT": "register_unavailable", "RCU": "rob_full", "SCHEDQ": "scheduler_full",
          "LQ": "load_queue_full", "SQ": "store_queue_full"}


def window(a):
    """Why the batch loops stay above their port bound: for each batch workload's hot loop in
    OUT/mca, llvm-mca (znver3) on one pass alone (the pass's own dependency chain, start to end)
    and in the steady state of 200 passes, with its dispatch stalls by cause and the FP
    scheduler's occupancy. When the steady cycles per pass come close to one pass alone,
    consecutive passes (independent chunks, for a learner) hardly overlap; the stall that stops
    dispatch says which buffer keeps them apart. Beside them, the measured cycles per pass of
    protocol.csv's one-thread median at limit.csv's clock."""
    ghz = float(next(csv.DictReader(open(os.path.join(a.out, "limit.csv"))))["ghz"])
    fig = {(r["build"], r["env"], r["workload"]): r
           for r in csv.DictReader(open(os.path.join(a.out, "figures.csv")))}
    rate = {(r["build"], r["env"], r["workload"]): float(r["threads_1_median_per_s"])
            for r in csv.DictReader(open(os.path.join(a.out, "protocol.csv")))}
    rows = []
    for f in fig.values():
        if not f["workload"].startswith("batch-"):
            continue
        key = (f["build"], f["env"], f["workload"])
        path = os.path.join(a.out, "mca", "-".join(key) + ".s")
        per_step = float(f["loop_passes_per_step"])
        measured = round(ghz * 1e9 / rate[key] / per_step, 1) if key in rate else ""
        rows.append(window_row(path, *key, 1, measured))
    # zen3_tick.py's loops, named NAME-ENV-WIDTH-kK, hold K chunks' ticks a pass.
    for path in sorted(glob.glob(os.path.join(a.ticks, "*-k[0-9]*.s")) if a.ticks else []):
        name, env, width, k = re.fullmatch(r"(\w+)-(\w+)-(x\d)-k(\d+)\.s",
                                           os.path.basename(path)).groups()
        rows.append(window_row(path, name, env, f"batch-learner {width}", int(k), ""))
    order = {b: i for i, b in enumerate(dict.fromkeys(r["build"] for r in rows))}
    rows.sort(key=lambda r: (ENVS.index(r["env"]), r["workload"], r["chunks_per_pass"],
                             order[r["build"]]))
    write_csv(os.path.join(a.out, "window.csv"), rows)
    text = render_window(rows, ghz)
    open(os.path.join(a.out, "window.md"), "w").write(text + "\n")
    print(text)


def window_row(path, build, env, workload, chunks, measured):
    one, many = mca_stats(path, 1), mca_stats(path, 200)
    row = {"build": build, "env": env, "workload": workload, "chunks_per_pass": chunks,
           "loop_instructions": sum(1 for _ in open(path)),
           "one_pass_cycles": one["cycles"],
           "steady_cycles_per_pass": round(many["cycles"] / 200, 2),
           "port_bound_per_pass": many["rthroughput"],
           "measured_cycles_per_pass": measured}
    row["overlap"] = round(1 - row["steady_cycles_per_pass"] / row["one_pass_cycles"], 3)
    for k, v in STALLS.items():
        row[f"{v}_share"] = round(many["stalls"][k] / many["cycles"], 4)
    row["fp_scheduler_mean"], row["fp_scheduler_size"] = many["fp_scheduler"]
    row["rob_size"] = many["rob"]
    return row


def mca_stats(path, iterations):
    """llvm-mca's total cycles, block throughput, dispatch stall cycles by cause, the FP
    scheduler's mean and size, and the reorder buffer's size, for `iterations` passes."""
    r = subprocess.run(["llvm-mca", "-mcpu=znver3", f"-iterations={iterations}",
                        "-dispatch-stats", "-scheduler-stats", "-retire-stats", path],
                       capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"llvm-mca failed on {path}:\n{r.stderr[-2000:]}")
    t = r.stdout
    num = lambda pat: float(re.search(pat, t).group(1))
    stalls = {k: num(rf"\n{k}\s+- [^:]*:\s+([0-9]+)") for k in STALLS}
    fp = re.search(r"\nZn3FP\s+([0-9]+)\s+[0-9]+\s+([0-9]+)", t)
    return {"cycles": num(r"Total Cycles:\s+([0-9]+)"),
            "rthroughput": num(r"Block RThroughput:\s+([0-9.]+)"), "stalls": stalls,
            "fp_scheduler": (int(fp.group(1)), int(fp.group(2))),
            "rob": int(num(r"Total ROB Entries:\s+([0-9]+)"))}


def write_csv(path, rows):
    tmp = path + ".partial"
    with open(tmp, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    os.replace(tmp, path)


def render_window(rows, ghz):
    lines = [
        f"Measured: the one-thread median of protocol.csv at {ghz} GHz. Overlap: 1 - steady / one "
        "pass alone. Stalls: the share of the steady state's cycles in which dispatch stopped "
        "for that cause.",
        "",
        "| env | workload | build | chunks / pass | instructions / pass | one pass alone | steady, per pass | port "
        "bound | measured | overlap | scheduler full | reorder buffer full | FP scheduler used "
        "(mean / size) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        m = r["measured_cycles_per_pass"]
        measured = f"{m:.1f}" if m != "" else "–"
        lines.append(
            f"| {r['env']} | {r['workload']} | {r['build']} | {r['chunks_per_pass']} | "
            f"{r['loop_instructions']} | "
            f"{r['one_pass_cycles']:.0f} | {r['steady_cycles_per_pass']:.1f} | "
            f"{r['port_bound_per_pass']:.1f} | {measured} | "
            f"{100 * r['overlap']:.0f}% | {100 * r['scheduler_full_share']:.0f}% | "
            f"{100 * r['rob_full_share']:.0f}% | {r['fp_scheduler_mean']} / "
            f"{r['fp_scheduler_size']} |")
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
    w = sub.add_parser("window", help="how far llvm-mca lets consecutive passes overlap")
    w.add_argument("--out", default="results/zen3/protocol")
    w.add_argument("--ticks", default="results/zen3/tick",
                   help="zen3_tick.py's output, whose loops are added ('' for none)")
    a = ap.parse_args()
    {"figures": figures, "report": report, "window": window}[a.cmd](a)


if __name__ == "__main__":
    main()
