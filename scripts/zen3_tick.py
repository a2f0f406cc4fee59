#!/usr/bin/env python3
"""The batch learner's tick, diagnosed without hardware counters (results/zen3/learner.md).

    python3 scripts/zen3_tick.py --bin BIN [--name NAME] [--env mountaincar] [--width x8]
                                 [--interleave K ...] [--seeds 32] [--episodes 1000]
                                 [--out results/zen3/tick] [--mcpu znver3]

For each interleave K, `BIN run --seeds 32 --episodes 1000 --threads 1 --interleave K` (Algorithm 1,
the paper's hyper-parameters; 32 learners are one batch group of 4 f64x8 chunks) runs under
callgrind, counting inside the batch engine only, with its cache and branch simulators (`--cache-sim=yes --branch-sim=yes`,
an L1 of 32 KiB and, as the last level, an L2 of 512 KiB: Zen 3's per-core caches, 8-way, 64-byte
lines), counting every instruction at its address. The tick is then read off the compiled code:

* **the hot loop**: the instructions of the hottest function executed in most of its passes.
  A pass is one block of K chunks (each chunk's tick steps N lanes); its count is the count most
  of the function's instructions share (the straight-line body);
* **llvm-mca** (`-mcpu`, default znver3) on that loop's instructions in address order, without
  its jumps (llvm-mca does not follow them): cycles per pass with the dependencies counted
  (`Total Cycles / Iterations`), beside its port bound (`Block RThroughput`), and the critical
  sequence of its bottleneck analysis. It assumes every load hits L1;
* **misses per learner-step** of the Q-row reads (`gather_rows`) and the update stores
  (`scatter_at`), by source line (objdump -l), and of every other access;
* **mispredicted branches per tick** (conditional and indirect, the whole workload);
* **spills**: executed stack loads and stores (`(%rsp)` operands) per tick, inside the loop.

Outputs `OUT/NAME-ENV-WIDTH-kK.s` (the loop llvm-mca read), `OUT/NAME-ENV-WIDTH-kK.mca.txt` (its report) and one row
per K in `OUT/tick.csv` (appended; pandas reads it). Deterministic: callgrind's counts and
llvm-mca's model do not depend on the machine's load.
"""

import argparse
import collections
import csv
import json
import os
import re
import subprocess
import sys
import tempfile

EVENTS = ["Ir", "Dr", "Dw", "I1mr", "D1mr", "D1mw", "ILmr", "DLmr", "DLmw", "Bc", "Bcm", "Bi", "Bim"]
# The batch engine's entry, `run_grouped` before the interleave and `run_probe` after (the group's
# `run` is inlined into it in some builds): its groups' set-up, ticks and episode ends, not the
# command line or the report. One function only: callgrind toggles collection at every entry of
# a match, so two nested matches would switch it off.
ENTRIES = ["ftql::engine::batch::run_probe", "ftql::engine::batch::run_grouped"]


def entry(binary):
    """The first of ENTRIES that `binary` defines (nm -C)."""
    names = subprocess.run(["nm", "-C", binary], capture_output=True, text=True, check=True).stdout
    for e in ENTRIES:
        if re.search(rf" {re.escape(e)}$", names, re.M):
            return e
    sys.exit(f"{binary} defines none of {ENTRIES}")


def read_callgrind(path):
    """Instruction address -> Counter of events (self cost; call lines skipped)."""
    costs = collections.defaultdict(collections.Counter)
    events = EVENTS
    last = 0
    skip_next = False
    with open(path) as f:
        for line in f:
            if line.startswith("events:"):
                events = line.split()[1:]
                continue
            if line.startswith("calls="):
                skip_next = True
                continue
            c = line[0]
            if not (c.isdigit() or c in "+-*"):
                continue
            parts = line.split()
            pos = parts[0]
            if pos == "*":
                addr = last
            elif pos.startswith("+"):
                addr = last + int(pos[1:], 0)
            elif pos.startswith("-"):
                addr = last - int(pos[1:], 0)
            else:
                addr = int(pos, 0)
            last = addr
            if skip_next:
                skip_next = False
                continue
            for e, v in zip(events, parts[1:]):
                costs[addr][e] += int(v)
    return costs


def disassemble(binary):
    """Address -> (function, mnemonic, operands, source "file:line") for every instruction."""
    out = {}
    proc = subprocess.Popen(["objdump", "-d", "-l", "--no-show-raw-insn", "-C", binary],
                            stdout=subprocess.PIPE, text=True)
    ins = re.compile(r"^\s*([0-9a-f]+):\s+(\S+)\s*(.*)$")
    fun = re.compile(r"^[0-9a-f]+ <(.*)>:$")
    src = re.compile(r"^(/\S+|\S+\.rs):(\d+)")
    f, where = None, ""
    for line in proc.stdout:
        m = fun.match(line)
        if m:
            f = m.group(1)
            continue
        m = src.match(line)
        if m:
            where = f"{os.path.basename(m.group(1))}:{m.group(2)}"
            continue
        m = ins.match(line)
        if m:
            ops = m.group(3).split("#")[0].strip()
            out[int(m.group(1), 16)] = (f, m.group(2), ops, where)
    proc.wait()
    return out


def source_lines(path, marker_fns):
    """Lines of simd.rs inside the named functions (`fn NAME` to the next `fn `)."""
    lines = open(path).read().split("\n")
    want = {}
    for name in marker_fns:
        inside = False
        for i, l in enumerate(lines, 1):
            if re.search(rf"\bfn {name}\b", l):
                inside = True
                continue
            if inside and re.search(r"\bfn \w+", l):
                inside = False
            if inside:
                want[f"simd.rs:{i}"] = name
    return want


def mca(region, mcpu, path):
    """llvm-mca's cycles per iteration, block throughput and critical sequence for `region`."""
    with open(path + ".s", "w") as f:
        for m, ops in region:
            f.write(f"{m} {ops}\n" if ops else f"{m}\n")
    r = subprocess.run(["llvm-mca", f"-mcpu={mcpu}", "-iterations=200", "-bottleneck-analysis",
                        path + ".s"], capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"llvm-mca failed:\n{r.stderr[-3000:]}")
    open(path + ".mca.txt", "w").write(r.stdout)
    num = lambda key: float(re.search(rf"{key}:\s+([0-9.]+)", r.stdout).group(1))
    its, total = num("Iterations"), num("Total Cycles")
    return {
        "mca_cycles_per_pass": round(total / its, 2),
        "mca_block_rthroughput": num("Block RThroughput"),
        "mca_ipc": num("IPC"),
        "mca_instructions": len(region),
        "mca_dependency_share": dependency_share(r.stdout),
    }


def dependency_share(text):
    """The share of the cycles with backend pressure that its analysis blames on register
    dependencies ("- Register Dependencies [ N% ]")."""
    m = re.search(r"Register Dependencies \[\s*([0-9.]+)%", text)
    return float(m.group(1)) / 100 if m else None


def profile(a, k, tmp):
    """Callgrind's costs of `BIN run --seeds 32 --episodes E --threads 1` inside the batch
    engine's entry (the learners alone), and the learner-steps they took (runs.csv)."""
    out, rows = os.path.join(tmp, f"k{k}.cg"), os.path.join(tmp, f"k{k}.csv")
    cmd = ["valgrind", "--tool=callgrind", "--dump-instr=yes", "--dump-line=no", "--cache-sim=yes",
           "--branch-sim=yes", "--D1=32768,8,64", "--LL=524288,8,64", "--I1=32768,8,64",
           f"--toggle-collect={a.entry}", f"--callgrind-out-file={out}", a.bin, "run",
           "--env", a.env, "--seeds", str(a.seeds), "--episodes", str(a.episodes), "--threads", "1",
           "--width", a.width, "--out", rows]
    if k is not None:
        cmd += ["--interleave", str(k)]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"valgrind failed:\n{r.stderr[-2000:]}")
    steps = sum(int(x["total_steps"]) for x in csv.DictReader(open(rows)))
    return read_callgrind(out), steps


def hot_loop(counts, dis, floor=None):
    """The hot loop in `counts` (address -> executed count), as (function, passes, the loop's
    addresses, its instructions without jumps for llvm-mca). The function is the one with the
    most executed instructions; a pass's count is the count most of its instructions share
    among those executed more than `floor` times (by default a twentieth of its hottest
    instruction's count: set-up and rare branches, such as episode ends, lie below); the loop is
    every instruction of it executed in at least half the passes."""
    by_fn = collections.Counter()
    for addr, n in counts.items():
        if addr in dis:
            by_fn[dis[addr][0]] += n
    hot = by_fn.most_common(1)[0][0]
    mine = {x: n for x, n in counts.items() if x in dis and dis[x][0] == hot}
    if floor is None:
        floor = max(mine.values()) / 20
    passes = collections.Counter(n for n in mine.values() if n > floor).most_common(1)[0][0]
    loop = sorted(x for x, n in mine.items() if n >= 0.5 * passes)
    region = [(dis[x][1], dis[x][2]) for x in loop if not dis[x][1].startswith(("j", "call", "ret"))]
    return hot, passes, loop, region


def analyse(a, k, costs, steps, dis, marks):
    lanes = 8 if a.width == "x8" else 4
    ticks = steps / lanes  # chunk-ticks of N lanes (padding lanes step too; none here)
    tot = collections.Counter()
    for c in costs.values():
        tot.update(c)
    if tot["Ir"] < steps:
        sys.exit(f"callgrind collected {tot['Ir']} instructions for {steps} learner-steps: "
                 f"does {a.entry} name the batch engine's entry in this build?")
    # (Counts below a twentieth of the ticks are set-up and episode ends, not the loop.)
    _, passes, loop, region = hot_loop({x: c["Ir"] for x, c in costs.items()}, dis, ticks / 20)
    row = {"name": a.name, "env": a.env, "width": a.width, "interleave": k,
           "seeds": a.seeds, "episodes": a.episodes, "learner_steps": steps, "chunk_ticks": round(ticks),
           "loop_passes": passes, "chunk_ticks_per_pass": round(ticks / passes, 3)}
    row["instructions_per_step"] = round(tot["Ir"] / steps, 2)
    row["loop_instructions_per_tick"] = round(sum(costs[x]["Ir"] for x in loop) / ticks, 1)
    # Memory, by what the access is for.
    part = collections.defaultdict(collections.Counter)
    for addr, c in costs.items():
        what = marks.get(dis[addr][3], "other") if addr in dis else "outside ftql"
        part[what].update(c)
    for what, label in [("gather_rows", "row_reads"), ("scatter_at", "update_stores"), ("other", "other")]:
        c = part[what]
        row[f"{label}_accesses_per_step"] = round((c["Dr"] + c["Dw"]) / steps, 3)
        row[f"{label}_l1_misses_per_step"] = round((c["D1mr"] + c["D1mw"]) / steps, 5)
        row[f"{label}_l2_misses_per_step"] = round((c["DLmr"] + c["DLmw"]) / steps, 6)
    row["mispredicts_per_tick"] = round((tot["Bcm"] + tot["Bim"]) / ticks, 4)
    row["branches_per_tick"] = round((tot["Bc"] + tot["Bi"]) / ticks, 2)
    # Spills: stack operands inside the loop, executed.
    sl = ss = 0
    for x in loop:
        m, ops = dis[x][1], dis[x][2]
        if "(%rsp)" not in ops or m.startswith("lea"):
            continue
        if ops.rstrip().endswith("(%rsp)"):
            ss += costs[x]["Ir"]
        else:
            sl += costs[x]["Ir"]
    row["stack_loads_per_tick"] = round(sl / ticks, 1)
    row["stack_stores_per_tick"] = round(ss / ticks, 1)
    path = os.path.join(a.out, f"{a.name}-{a.env}-{a.width}-k{k}")
    m = mca(region, a.mcpu, path)
    row.update(m)
    row["mca_cycles_per_tick"] = round(m["mca_cycles_per_pass"] / (ticks / passes), 2)
    row["mca_cycles_per_step"] = round(row["mca_cycles_per_tick"] / lanes, 3)
    return row


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--bin", required=True)
    ap.add_argument("--name", default="build")
    ap.add_argument("--env", default="mountaincar")
    ap.add_argument("--width", default="x8", choices=["x4", "x8"])
    ap.add_argument("--interleave", type=int, nargs="*", default=[None],
                    help="the learner's interleaves to diagnose (none given: the build's default, "
                         "without the flag, so a build that predates it runs too)")
    ap.add_argument("--seeds", type=int, default=32, help="learners: 32 is one group of 4 f64x8 chunks")
    ap.add_argument("--episodes", type=int, default=1000)
    ap.add_argument("--out", default="results/zen3/tick")
    ap.add_argument("--mcpu", default="znver3")
    a = ap.parse_args()
    a.entry = entry(a.bin)
    os.makedirs(a.out, exist_ok=True)
    here = os.path.dirname(os.path.abspath(__file__))
    marks = source_lines(os.path.join(here, "..", "src", "simd.rs"), ["gather_rows", "scatter_at"])
    dis = disassemble(a.bin)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for k in a.interleave:
            print(f"profiling {a.name} {a.env} {a.width} interleave {k} ...", file=sys.stderr)
            costs, steps = profile(a, k, tmp)
            rows.append(analyse(a, k if k is not None else "default", costs, steps, dis, marks))
    path = os.path.join(a.out, "tick.csv")
    new = not os.path.exists(path)
    with open(path, "a", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        if new:
            w.writeheader()
        w.writerows(rows)
    for r in rows:
        print(json.dumps(r))


if __name__ == "__main__":
    main()
