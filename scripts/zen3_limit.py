#!/usr/bin/env python3
"""The throughput limit of the batch workloads on AMD Zen 3, from their compiled code.

    python3 scripts/zen3_limit.py [--bin target/cpu-v3/release/ftql] [--out results/zen3]
                                  [--ghz 2.245] [--cores 2]

For each environment and each batch workload (random-action env, Algorithm 1 learner), the workload
runs alone under `valgrind --tool=callgrind --dump-instr=yes` (`ftql bench --only W --profile`), and
every instruction executed inside the bench's workload function (`COLLECT`) is counted at its
address; `objdump -d` names the instruction at each
address. That gives the dynamic instruction mix per lane-step (a car or learner step), which a
port model of Zen 3 turns into a lower bound of cycles per lane-step:

  resource              capacity per cycle   instructions
  dispatch              6 macro-ops          every instruction (one macro-op each; gathers more)
  FP pipes, all         4 (FP0-FP3)          every vector/FP instruction
  FP multiply / FMA     2 (FP0, FP1)         vmul*, vfmadd*, vcmp*, vblendv*, vround*
  FP add                2 (FP2, FP3)         vadd*, vsub*, vmin*, vmax*, conversions
  shuffles              2 (FP1, FP2)         vperm*, vshuf*, vunpck*, vinsert*, vextract*, vbroadcast*
  divider               1 per 4.5 cycles     vdivpd/divsd (Zen 3's ymm reciprocal throughput)
  loads                 3 (2 of 256 bits)    memory source operands and loads
  stores                2 (1 of 256 bits)    memory destinations
  integer ALUs          4                    scalar integer instructions
  branches              2                    jumps and calls
  gathers               1 per 4 cycles       vgatherqpd/vgatherdpd ymm (plus 4 loads each)

The capacities are AMD's Software Optimization Guide for family 19h and Agner Fog's instruction
tables for Zen 3, rounded; the model ignores latency chains and the front end, so the bound is
optimistic and a workload at 60% of it is doing well. The limit in lane-steps/s is
`ghz * 1e9 * cores / (cycles per lane-step)`, with the clock measured here (a dependent chain of
1-cycle adds: about 3.2 GHz on this VM, whose /proc/cpuinfo says 2.245). The output is `OUT/limit.csv` (one row per
workload) and `OUT/mix.csv` (the instruction mix, class by class) for pandas; the measured rates
beside them come from `ftql bench` (`OUT/bench.json`, one run per environment, the same build).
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

import zen3_tick

ENVS = ["mountaincar", "cartpole", "acrobot"]
WORKLOADS = ["batch-env", "batch-learner"]
# Only what `ftql bench` runs inside its workload function is counted (with --only, the one
# workload, and the thread pools it makes), not start-up or argument parsing. (The kernels are
# inlined into it on some environments, so no narrower symbol serves every one.)
COLLECT = "ftql::bench::run_env*"

# (resource, capacity per cycle)
CAPACITY = {
    "dispatch": 6.0,
    "fp_all": 4.0,
    "fp_mul": 2.0,
    "fp_add": 2.0,
    "shuffle": 2.0,
    "divider": 1 / 4.5,
    "load": 3.0,
    "load256": 2.0,
    "store": 2.0,
    "store256": 1.0,
    "int_alu": 4.0,
    "branch": 2.0,
    "gather": 1 / 4.0,
}


def classify(mnem, ops):
    """The resources one instruction uses, as {resource: count}."""
    use = collections.Counter()
    m = mnem
    wide = "%ymm" in ops
    vector = m.startswith("v") or "%xmm" in ops or "%ymm" in ops
    use["dispatch"] += 1
    # Memory operands, AT&T syntax: the destination is the last operand.
    parts = split_ops(ops)
    mem = [i for i, p in enumerate(parts) if "(" in p]
    is_store = bool(mem) and mem[-1] == len(parts) - 1 and not m.startswith(("cmp", "test", "vcmp", "vptest", "vucomi", "ucomi", "push", "vgather", "j", "call", "prefetch"))
    if m.startswith("lea"):
        mem, is_store = [], False
    if mem and not is_store:
        use["load"] += 1
        if wide:
            use["load256"] += 1
    if is_store:
        use["store"] += 1
        if wide:
            use["store256"] += 1
        if m.startswith(("add", "sub", "and", "or", "xor", "inc", "dec")):
            use["load"] += 1  # read-modify-write
    if m.startswith("vgather"):
        use["gather"] += 1
        use["load"] += 4
        use["dispatch"] += 3
        use["fp_all"] += 1
        return use
    if m.startswith(("j", "call", "ret")):
        use["branch"] += 1
        return use
    if vector and not m.startswith(("vmov", "vzeroupper", "movq", "movd")) or m.startswith(("vmovmsk", "vmovddup")):
        use["fp_all"] += 1
        if re.match(r"v?(div|sqrt)", m):
            use["divider"] += 1
        elif re.match(r"v?(mul|fmadd|fmsub|fnmadd|fnmsub|cmp|blendv|round|pmul)", m):
            use["fp_mul"] += 1
        elif re.match(r"v?(add|sub|min|max|cvt|hadd)", m):
            use["fp_add"] += 1
        elif re.match(r"v?(perm|shuf|unpck|insert|extract|broadcast|pshuf|palignr|pack|punpck|movddup|movmsk)", m):
            use["shuffle"] += 1
        return use
    if vector:
        # Register moves are eliminated or take any FP pipe; loads and stores were counted above.
        if not mem:
            use["fp_all"] += 1
        return use
    if not mem or is_store or m.startswith(("add", "sub", "and", "or", "xor", "cmp", "test")):
        if not m.startswith(("mov", "push", "pop", "nop")) or not mem:
            use["int_alu"] += 1
    return use


def split_ops(ops):
    """Operands split on commas outside parentheses."""
    out, depth, cur = [], 0, ""
    for ch in ops:
        if ch == "(":
            depth += 1
        elif ch == ")":
            depth -= 1
        if ch == "," and depth == 0:
            out.append(cur.strip())
            cur = ""
        else:
            cur += ch
    if cur.strip():
        out.append(cur.strip())
    return out


def class_of(mnem, use):
    """A short class for the mix table."""
    for r in ["gather", "divider", "fp_mul", "fp_add", "shuffle"]:
        if use.get(r):
            return r
    if use.get("branch"):
        return "branch"
    if use.get("store"):
        return "store"
    if use.get("load"):
        return "load"
    if use.get("fp_all"):
        return "fp_other"
    return "int_alu"


def read_callgrind(path):
    """Instruction address -> executed count (self cost, not call costs): the Ir column of
    zen3_tick.read_callgrind, which reads every event."""
    return collections.Counter({a: c["Ir"] for a, c in zen3_tick.read_callgrind(path).items()})


def disassemble(binary, wanted):
    """Address -> (mnemonic, operands) for the addresses in `wanted`."""
    out = {}
    proc = subprocess.Popen(["objdump", "-d", "--no-show-raw-insn", binary], stdout=subprocess.PIPE, text=True)
    pat = re.compile(r"^\s*([0-9a-f]+):\s+(\S+)\s*(.*)$")
    for line in proc.stdout:
        m = pat.match(line)
        if not m:
            continue
        a = int(m.group(1), 16)
        if a in wanted:
            out[a] = (m.group(2), m.group(3).split("#")[0].strip())
    proc.wait()
    return out


CLOCK_C = r"""
#include <stdio.h>
#include <time.h>
int main(void) {
    unsigned long x = 0, n = 400000000UL;
    struct timespec a, b;
    clock_gettime(CLOCK_MONOTONIC, &a);
    for (unsigned long i = 0; i < n; i++)
        __asm__ volatile("add $1,%0\n\tadd $1,%0\n\tadd $1,%0\n\tadd $1,%0\n\tadd $1,%0\n\t"
                         "add $1,%0\n\tadd $1,%0\n\tadd $1,%0\n\tadd $1,%0\n\tadd $1,%0" : "+r"(x));
    clock_gettime(CLOCK_MONOTONIC, &b);
    printf("%.4f\n", 10.0 * n / ((b.tv_sec - a.tv_sec) + (b.tv_nsec - a.tv_nsec) * 1e-9) / 1e9);
    return (int)(x & 1);
}
"""


def clock_ghz():
    """The core clock under load: ten dependent 1-cycle adds per iteration (the loop's own
    instructions run beside them), so adds per second is cycles per second. The median of 5. A VM's
    /proc/cpuinfo shows the nominal clock, not the boost it runs at."""
    with tempfile.TemporaryDirectory() as tmp:
        src, exe = os.path.join(tmp, "clock.c"), os.path.join(tmp, "clock")
        open(src, "w").write(CLOCK_C)
        subprocess.run(["gcc", "-O2", "-o", exe, src], check=True)
        runs = sorted(float(subprocess.run([exe], capture_output=True, text=True).stdout) for _ in range(5))
    return runs[2]


def profile(binary, env, workload, tmp):
    out = os.path.join(tmp, f"{env}-{workload}.cg")
    cmd = ["valgrind", "--tool=callgrind", "--dump-instr=yes", "--dump-line=no",
           f"--toggle-collect={COLLECT}",
           f"--callgrind-out-file={out}", binary, "bench", "--only", workload, "--profile",
           "--reps", "1", "--threads", "1", "--warmup", "0", "--env", env, "--json"]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"valgrind failed for {env} {workload}:\n{r.stderr[-2000:]}")
    report = json.loads(r.stdout)
    steps = report[workload.replace("-", "_")]["steps"]
    return read_callgrind(out), steps


def render(limits, a):
    """limit.md: the limit table, every number from limit.csv's rows."""
    cpu = json.load(open(os.path.join(a.out, f"bench-{limits[0]['env']}.json")))["machine"]
    lines = [
        "# The batch workloads at the limit of this CPU",
        "",
        f"Made by `scripts/zen3_limit.py` on {cpu['cpu']} ({cpu['cores']} cores, clock measured at "
        f"{a.ghz:.2f} GHz), build `{a.bin}` ({' '.join(cpu['target_features'])}, lanes {cpu['lane_width']}). "
        "Instructions are callgrind's counts of the workload alone, per lane-step; the bound is the "
        "busiest Zen 3 resource of the port model in the script's docstring; the limit is "
        f"{a.cores} cores at that clock. Measured is `ftql bench` on {a.cores} threads, median of "
        f"{a.reps}, the same binary. Steps are car-steps (env) or learner-steps (learner).",
        "",
        "| env | workload | instructions / step | cycles / step (bound) | limit, M/s | measured, M/s | measured / limit |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in limits:
        lines.append(
            f"| {r['env']} | {r['workload']} | {r['instructions_per_lane_step']:.1f} | "
            f"{r['cycles_per_lane_step']:.2f} ({r['bound_by']}) | {r['limit_per_s'] / 1e6:.0f} | "
            f"{r['measured_per_s'] / 1e6:.0f} | {100 * r['measured_over_limit']:.0f}% |"
        )
    lines += ["", "Cycles per step on each resource (the bound is the largest):", "",
              "| env | workload | " + " | ".join(CAPACITY) + " |", "|---|---|" + "---|" * len(CAPACITY)]
    for r in limits:
        lines.append(f"| {r['env']} | {r['workload']} | " + " | ".join(f"{r['cycles_' + k]:.2f}" for k in CAPACITY) + " |")
    lines += ["", "The instruction mix per step is `mix.csv`; `limit.csv` has every column above.", ""]
    return "\n".join(lines)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--bin", default="target/cpu-v3/release/ftql")
    ap.add_argument("--out", default="results/zen3")
    ap.add_argument("--ghz", type=float, help="the clock; measured by a dependent add chain if not given")
    ap.add_argument("--cores", type=int, default=2)
    ap.add_argument("--reps", type=int, default=5, help="ftql bench repetitions for the measured rates")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    if a.ghz is None:
        a.ghz = clock_ghz()
        print(f"clock: {a.ghz:.3f} GHz (dependent adds per second)", file=sys.stderr)
    limits, mixes = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for env in ENVS:
            for w in WORKLOADS:
                print(f"profiling {env} {w} ...", file=sys.stderr)
                counts, steps = profile(a.bin, env, w, tmp)
                dis = disassemble(a.bin, set(counts))
                total = collections.Counter()
                mix = collections.Counter()
                unknown = 0
                for addr, n in counts.items():
                    if addr not in dis:
                        unknown += n  # outside the binary (libc, the loader)
                        total["dispatch"] += n
                        total["int_alu"] += n
                        mix["outside ftql"] += n
                        continue
                    mnem, ops = dis[addr]
                    use = classify(mnem, ops)
                    for r, k in use.items():
                        total[r] += k * n
                    mix[class_of(mnem, use)] += n
                instr = sum(counts.values())
                per = {r: total[r] / steps for r in CAPACITY}
                cycles = {r: per[r] / CAPACITY[r] for r in CAPACITY}
                bound = max(cycles, key=cycles.get)
                cyc = cycles[bound]
                limits.append({
                    "env": env, "workload": w, "lane_steps": steps, "ghz": round(a.ghz, 3), "cores": a.cores,
                    "instructions_per_lane_step": round(instr / steps, 3),
                    "cycles_per_lane_step": round(cyc, 4), "bound_by": bound,
                    "limit_per_s": round(a.ghz * 1e9 * a.cores / cyc),
                    **{f"cycles_{r}": round(v, 4) for r, v in cycles.items()},
                    "outside_ftql_share": round(unknown / instr, 4),
                })
                for k, n in sorted(mix.items(), key=lambda kv: -kv[1]):
                    mixes.append({"env": env, "workload": w, "class": k, "per_lane_step": round(n / steps, 3)})
    # The measured rates, the same binary at full size on every core, after the profiles (which
    # count instructions, so the machine's load does not matter to them; it does to these).
    for r in limits:
        path = os.path.join(a.out, f"bench-{r['env']}.json")
        if not os.path.exists(path):
            print(f"measuring {r['env']} ...", file=sys.stderr)
            out = subprocess.run([a.bin, "bench", "--reps", str(a.reps), "--threads", str(a.cores),
                                  "--env", r["env"], "--json"], capture_output=True, text=True, check=True)
            open(path, "w").write(out.stdout)
        b = json.load(open(path))[r["workload"].replace("-", "_")]
        r["measured_per_s"] = round(b["threads_all"])
        r["measured_over_limit"] = round(b["threads_all"] / r["limit_per_s"], 3)
    with open(os.path.join(a.out, "limit.md"), "w") as f:
        f.write(render(limits, a))
    with open(os.path.join(a.out, "limit.csv"), "w", newline="") as f:
        wr = csv.DictWriter(f, fieldnames=list(limits[0]))
        wr.writeheader()
        wr.writerows(limits)
    with open(os.path.join(a.out, "mix.csv"), "w", newline="") as f:
        wr = csv.DictWriter(f, fieldnames=list(mixes[0]))
        wr.writeheader()
        wr.writerows(mixes)
    for r in limits:
        print(f"{r['env']:<12} {r['workload']:<14} {r['instructions_per_lane_step']:>8} instr/step  "
              f"{r['cycles_per_lane_step']:>7} cycles/step ({r['bound_by']})  limit {r['limit_per_s'] / 1e6:8.1f} M/s")


if __name__ == "__main__":
    main()
