#!/usr/bin/env python3
"""The house rules of src/, checked: no two files import each other (no cycle of any length
between modules), and no import runs upward (the learners below the engines, the environments
below the learners). Doc comments and tests are left out; `use`, paths in code and re-exports
count. Exits 1 and names the files when a rule is broken.

Usage: python3 scripts/check_layout.py [SRC_DIR]
"""

import collections
import os
import re
import sys

# Rooms, lowest first: an import may only point at its own room or a lower one.
ORDER = ["simd", "rng", "error", "fsio", "pyfmt", "numpy_random", "stats", "grid", "metrics",
         "finite_time", "nn", "env", "learn", "engine", "bench", "study", "report", "fuzzing"]


def modules(root):
    files = {}
    for d, _, fs in os.walk(root):
        for f in fs:
            if f.endswith(".rs"):
                p = os.path.join(d, f)
                mod = os.path.relpath(p, root)[:-3].replace(os.sep, "::")
                mod = re.sub(r"::mod$", "", mod)
                if mod in ("lib", "main") or mod.startswith("cli"):
                    continue
                src = open(p).read().split("#[cfg(test)]")[0]
                src = "\n".join(l for l in src.split("\n") if not l.strip().startswith("//"))
                files[mod] = src
    return files


def edges(files):
    mods = set(files)

    def resolve(path, cur):
        parts = path.split("::")
        if parts[0] == "crate":
            parts = parts[1:]
        else:  # super
            base = cur.split("::")
            while parts and parts[0] == "super":
                base, parts = base[:-1], parts[1:]
            parts = base + parts
        for k in range(len(parts), 0, -1):
            m = "::".join(parts[:k])
            if m in mods:
                return m
        return None

    out = set()
    for m, src in files.items():
        for u in re.findall(r"\b((?:crate|super)(?:::\w+)+)", src):
            t = resolve(u, m)
            if t and t != m and not m.startswith(t + "::") and not t.startswith(m + "::"):
                out.add((m, t))
    return out


def cycles(es):
    g = collections.defaultdict(set)
    for a, b in es:
        g[a].add(b)
    index, low, stack, on, found = {}, {}, [], set(), []
    counter = [0]

    def strong(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in g[v]:
            if w not in index:
                strong(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                found.append(sorted(comp))

    sys.setrecursionlimit(10000)
    for v in list(g):
        if v not in index:
            strong(v)
    return found


def main():
    root = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "..", "src")
    files = modules(root)
    es = edges(files)
    rank = {r: i for i, r in enumerate(ORDER)}
    upward = sorted((a, b) for a, b in es
                    if rank.get(a.split("::")[0], -1) < rank.get(b.split("::")[0], -1)
                    and a.split("::")[0] in rank and b.split("::")[0] in rank)
    cyc = cycles(es)
    for c in cyc:
        print("cycle between:", ", ".join(c))
    for a, b in upward:
        print(f"upward import: {a} -> {b}")
    print(f"{len(files)} modules, {len(es)} imports between them: "
          f"{len(cyc)} cycles, {len(upward)} upward imports")
    sys.exit(1 if cyc or upward else 0)


if __name__ == "__main__":
    main()
