#!/usr/bin/env python3
"""Flat report of the hottest ftql source lines from a `perf record --call-graph dwarf` profile.

    scripts/flat_lines.py PERF_DATA BINARY [--top N] [--title TEXT] > top-ftql-lines.txt

perf's own `--sort srcline` charges a sample to the innermost inlined frame, which in ftql is
usually a line of the compiler's intrinsics file (`avx512f.rs`) or of `core`; its call graph is
dominated by rayon's frames. This report answers the profiler's question instead, "which line of
ftql is hot": each sample is charged to the first frame, walking out from the leaf, whose source
file is ftql's own `src/`, with inlined frames expanded (binutils `addr2line -i`), so an inlined
intrinsic counts for the ftql line that called it and rayon/std frames are stepped over.

Addresses come from `perf script --no-demangle -F ip,sym,symoff,dso` as symbol + offset, resolved
against the binary's own symbol table (`nm`): perf prints file offsets, not virtual addresses.
Return addresses (every frame but the leaf) are looked up at address - 1, the call instruction.
Needs: perf, binutils (nm, addr2line), Python 3 standard library only.
"""

import argparse
import collections
import os
import re
import subprocess
import sys

FRAME = re.compile(r"^\s*([0-9a-f]+)\s+(\S+)\+0x([0-9a-f]+)\s+\((.*)\)\s*$")


def samples(perf_data):
    """Yields each sample's call chain as a list of (symbol, offset, dso), leaf first."""
    out = subprocess.run(
        ["perf", "script", "-i", perf_data, "--no-demangle", "--no-inline", "-F", "ip,sym,symoff,dso"],
        check=True, capture_output=True, text=True,
    ).stdout
    chain = []
    for line in out.splitlines():
        if not line.strip():
            if chain:
                yield chain
            chain = []
            continue
        m = FRAME.match(line)
        chain.append((m.group(2), int(m.group(3), 16), m.group(4)) if m else (None, 0, "?"))
    if chain:
        yield chain


def symbol_table(binary):
    table = {}
    out = subprocess.run(["nm", "--defined-only", binary], check=True, capture_output=True, text=True).stdout
    for line in out.splitlines():
        parts = line.split()
        if len(parts) == 3:
            table.setdefault(parts[2], int(parts[0], 16))
    return table


def resolve(binary, addresses):
    """address -> [(function, file, line)], innermost inlined frame first."""
    addresses = sorted(addresses)
    text = "".join(f"{a:#x}\n" for a in addresses)
    out = subprocess.run(["addr2line", "-e", binary, "-i", "-f", "-C", "-a"], input=text,
                         check=True, capture_output=True, text=True).stdout.splitlines()
    frames, cur, i = {}, None, 0
    while i < len(out):
        line = out[i]
        if re.fullmatch(r"0x[0-9a-f]+", line):
            cur = int(line, 16)
            frames[cur] = []
            i += 1
            continue
        func, loc = line, out[i + 1] if i + 1 < len(out) else "??:0"
        file, _, ln = loc.rpartition(":")
        ln = ln.split()[0] if ln else "?"
        frames[cur].append((func, file, ln))
        i += 2
    return frames


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("perf_data")
    ap.add_argument("binary")
    ap.add_argument("--top", type=int, default=40)
    ap.add_argument("--title", default="")
    ap.add_argument("--through", action="append", default=None, metavar="FILE",
                    help="ftql files of one-line wrappers to step through to their caller "
                         "(default: src/simd.rs, the lane type's wrappers over intrinsics)")
    args = ap.parse_args()
    root = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
    src = os.path.join(root, "src") + os.sep
    binary = os.path.abspath(args.binary)
    through = {os.path.join(root, f) for f in (args.through or ["src/simd.rs"])}

    syms = symbol_table(binary)
    chains = list(samples(args.perf_data))
    wanted = set()
    for chain in chains:
        for depth, (sym, off, dso) in enumerate(chain):
            if os.path.abspath(dso) == binary and sym in syms:
                wanted.add(syms[sym] + off - (depth > 0))
    frames = resolve(binary, wanted)

    by_line, by_func, outside = collections.Counter(), collections.Counter(), collections.Counter()
    funcs = {}
    for chain in chains:
        hit = None
        for depth, (sym, off, dso) in enumerate(chain):
            if os.path.abspath(dso) != binary or sym not in syms:
                continue
            for func, file, ln in frames.get(syms[sym] + off - (depth > 0), []):
                if file.startswith(src):
                    hit = hit or (os.path.relpath(file, root), ln, func)
                    if file not in through:
                        hit = (os.path.relpath(file, root), ln, func)
                        break
            else:
                continue
            if hit:
                break
        if hit:
            key = f"{hit[0]}:{hit[1]}"
            by_line[key] += 1
            by_func[hit[2]] += 1
            funcs[key] = hit[2]
        else:
            leaf = chain[0] if chain else (None, 0, "?")
            outside[os.path.basename(leaf[2])] += 1

    total = len(chains)
    charged = sum(by_line.values())
    pct = lambda n: 100.0 * n / total if total else 0.0
    lines_cache = {}

    def source(key):
        path, _, ln = key.rpartition(":")
        if path not in lines_cache:
            try:
                with open(os.path.join(root, path)) as f:
                    lines_cache[path] = f.read().splitlines()
            except OSError:
                lines_cache[path] = []
        text = lines_cache[path]
        return text[int(ln) - 1].strip() if ln.isdigit() and 0 < int(ln) <= len(text) else ""

    print(f"# Hottest ftql source lines{': ' + args.title if args.title else ''}")
    print("# Each sample is charged to the innermost frame in ftql's src/ (inlined intrinsics, core and")
    print("# std frames count for the ftql line that called them; rayon frames are stepped over; lines of")
    print(f"# {', '.join(sorted(os.path.relpath(t, root) for t in through))} count for their caller).")
    print(f"# {total} samples; {charged} ({pct(charged):.1f}%) charged to an ftql line; "
          f"{total - charged} ({pct(total - charged):.1f}%) with no ftql frame (listed at the end).")
    print()
    print(f"{'self%':>6} {'cum%':>6} {'samples':>8}  {'location':<32} {'function':<40} source")
    cum = 0
    for key, n in by_line.most_common(args.top):
        cum += n
        func = funcs[key]
        func = func if len(func) <= 40 else "…" + func[-39:]
        print(f"{pct(n):6.2f} {pct(cum):6.2f} {n:8d}  {key:<32} {func:<40} {source(key)}")
    print()
    print("# By ftql function (the function that holds the charged line, inlined or not)")
    print(f"{'self%':>6} {'samples':>8}  function")
    for func, n in by_func.most_common(15):
        print(f"{pct(n):6.2f} {n:8d}  {func}")
    print()
    print("# Samples with no ftql frame, by the leaf's object")
    for obj, n in outside.most_common(8):
        print(f"{pct(n):6.2f} {n:8d}  {obj}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
