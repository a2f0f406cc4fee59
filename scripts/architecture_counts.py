#!/usr/bin/env python3
"""The architecture's sizes, counted the same way for any checkout: the items of the environment
trait, the code naming Mountain Car outside its folder, the places a hyper-parameter is declared,
the files a new task touches outside its folder (scripts/task_footprint.py's rule), the largest
files and the long functions. Give two checkouts to get a before/after table.

    python3 scripts/architecture_counts.py [--before DIR] [ROOT] [--out FILE.md]

Rules (each count is of code, comments and doc comments left out):
- trait items: the `const`, `type` and `fn` items of `pub trait Environment` in src/env/ (and of
  the traits its former items moved to, where they exist);
- imports of the learners from src/env/: code lines naming `crate::learn`, `crate::grid` (the
  tabular learners' grid), or a room above them;
- Mountain Car outside its folder: lines of src/ and python/src/ outside src/env/mountaincar/
  that name its types (`MountainCar` not followed by `-`, `mountaincar::`, `EnvSettings`);
- declarations of a hyper-parameter: lines that declare it as a struct field (`pub name: Type`), give
  it a default (`name: <number>`), or key it by string (`"name"`), in src/ and python/ (Rust and
  Python), tests aside;
- functions: `fn` items outside `#[cfg(test)]` modules, from their signature to their closing
  brace.
"""

import argparse
import pathlib
import re
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))

HYPER = ["alpha", "epsilon", "lr"]
KERNELS = {"src/simd.rs", "src/nn/gemm.rs"}
# Fields of the code that uses a value under the same name, not the option: PER's exponent, the
# optimiser's step size, an episode's record, a batch lane's current epsilon.
USERS = {"src/learn/deep/per.rs", "src/nn/adam.rs", "src/learn/record.rs", "src/engine/batch/lanes.rs"}


def code_lines(text):
    """The lines of `text` that are code: comments stripped, `#[cfg(test)]` modules cut."""
    out = []
    depth_cut = None
    depth = 0
    pending_test = False
    for line in text.split("\n"):
        s = line.strip()
        if s.startswith("//"):
            out.append("")
            continue
        code = re.sub(r"//.*", "", line)
        if s.startswith("#[cfg(test)]"):
            pending_test = True
        opens, closes = code.count("{"), code.count("}")
        if pending_test and re.match(r"\s*(pub\s+)?mod\s+\w+\s*\{", code):
            depth_cut = depth
            pending_test = False
        elif pending_test and re.match(r"\s*(pub\s+)?mod\s+\w+\s*;", code):
            pending_test = False
        keep = depth_cut is None
        depth += opens - closes
        if depth_cut is not None and depth <= depth_cut:
            depth_cut = None
        out.append(code if keep else "")
    return out


def rust_files(root, dirs=("src", "python/src")):
    return sorted(p for d in dirs for p in (root / d).rglob("*.rs"))


def trait_items(root, name="Environment", folder="src/env"):
    for p in (root / folder).rglob("*.rs"):
        lines = code_lines(p.read_text())
        for i, l in enumerate(lines):
            if re.match(rf"pub trait {name}\b", l.strip()):
                depth, items = 0, {"const": 0, "type": 0, "fn": 0}
                for m in lines[i:]:
                    if depth == 1:
                        k = re.match(r"\s*(const|type|fn)\b", m)
                        if k:
                            items[k.group(1)] += 1
                    depth += m.count("{") - m.count("}")
                    if depth == 0 and "}" in m:
                        break
                return items
    return None


def env_imports(root):
    pat = re.compile(r"crate::(learn|grid|engine|metrics|report|study)\b")
    return sum(1 for p in (root / "src/env").rglob("*.rs") for l in code_lines(p.read_text()) if pat.search(l))


def mountaincar_outside(root):
    pat = re.compile(r"MountainCar(?![-\w])|\bmountaincar::|\bEnvSettings\b")
    files, lines = set(), 0
    for p in rust_files(root):
        rel = str(p.relative_to(root))
        if rel.startswith("src/env/mountaincar/"):
            continue
        for l in code_lines(p.read_text()):
            if pat.search(l):
                files.add(rel)
                lines += 1
    return len(files), lines


def declarations(root, name):
    pats = [
        # a field `pub name: Type`, or an entry of the option macros (`opt name: T = ...`)
        re.compile(rf"\b(pub(\([\w:]+\))?|opt|flag)\s+{name}\s*:"),
        re.compile(rf"\b{name}\s*:\s*-?[0-9.]"),  # a default `name: 0.2`
        re.compile(rf"(?<!set_item\()[\"']{name}[\"']"),  # a string key (not a result column)
        re.compile(rf"\b{name}\s*(:\s*[\w\[\]|. ]+)?\s*=\s*[-0-9.N]"),  # a Python default
    ]
    places = []
    files = [p for p in rust_files(root)] + sorted((root / "python").rglob("*.py")) + sorted(
        (root / "python").rglob("*.pyi"))
    for p in files:
        rel = str(p.relative_to(root))
        if "/tests/" in rel or rel.startswith("python/tests") or "test_" in p.name or rel in USERS:
            continue
        text = p.read_text()
        lines = code_lines(text) if p.suffix == ".rs" else [re.sub(r"#.*", "", l) for l in text.split("\n")]
        for i, l in enumerate(lines):
            if p.suffix != ".rs" and not re.search(rf"\b{name}\b", l):
                continue
            # a result column's name, alone on its line after `set_item(` (as rustfmt splits it)
            if i > 0 and lines[i - 1].rstrip().endswith("set_item(") and re.fullmatch(
                    rf"\s*[\"']{name}[\"'],\s*", l):
                continue
            if any(q.search(l) for q in (pats[:3] if p.suffix == ".rs" else pats[1:])):
                places.append(f"{rel}:{i + 1}")
    return places


def functions(root):
    """(file, name, lines, explained) of every non-test fn with a body; `explained` when the
    comment above it says why it is one piece (a line starting `// One piece`)."""
    out = []
    for p in rust_files(root):
        rel = str(p.relative_to(root))
        raw = p.read_text().split("\n")
        lines = code_lines(p.read_text())
        i = 0
        while i < len(lines):
            m = re.match(r"\s*(pub(\([\w:]+\))?\s+)?(const\s+)?(unsafe\s+)?(extern\s+\"C\"\s+)?fn\s+(\w+)", lines[i])
            if not m:
                i += 1
                continue
            # the body opens at the first `{` after the signature, unless a `;` ends it first
            j, depth, opened = i, 0, False
            while j < len(lines):
                seg = lines[j]
                if not opened:
                    b, s = seg.find("{"), seg.find(";")
                    if s >= 0 and (b < 0 or s < b) and not re.search(r"\[.*;.*\]", seg):
                        break
                    if b >= 0:
                        opened = True
                        depth += seg[b:].count("{") - seg[b:].count("}")
                        if depth == 0:
                            break
                        j += 1
                        continue
                else:
                    depth += seg.count("{") - seg.count("}")
                    if depth <= 0:
                        break
                j += 1
            if opened:
                k = i - 1
                while k >= 0 and raw[k].strip().startswith(("//", "#[")):
                    k -= 1
                why = any(raw[x].strip().startswith("// One piece") for x in range(k + 1, i))
                out.append((rel, m.group(6), j - i + 1, why))
            i += 1
    return out


def largest(root, n=8):
    sizes = [(len(p.read_text().split("\n")) - 1, str(p.relative_to(root))) for p in rust_files(root)]
    return sorted(sizes, reverse=True)[:n]


def python_footprint(root):
    """Per task, the Python package's modules whose code names it (task_footprint.py's rule)."""
    from task_footprint import python_code
    rows = {}
    for folder in sorted((root / "src/env").iterdir()):
        if (folder / "mod.rs").exists():
            word = re.compile(folder.name, re.I)
            rows[folder.name] = sum(1 for p in sorted((root / "python/ftql").glob("*.py"))
                                    if word.search(python_code(p.read_text())))
    return rows


def footprint(root):
    sources = rust_files(root)
    rows = {}
    for folder in sorted((root / "src/env").iterdir()):
        if not (folder / "mod.rs").exists():
            continue
        task = folder.name
        pattern = re.compile(rf"\b{task}::|\bmod {task}\b")
        rows[task] = sum(1 for p in sources if folder not in p.parents and pattern.search(p.read_text()))
    return rows


def counts(root):
    root = pathlib.Path(root).resolve()
    fns = functions(root)
    t = trait_items(root)
    mc_files, mc_lines = mountaincar_outside(root)
    c = {
        "trait Environment: items (const + type + fn)": f"{sum(t.values())} ({t['const']} + {t['type']} + {t['fn']})",
        "Mountain Car named outside its folder: files / lines": f"{mc_files} / {mc_lines}",
    }
    # Where the trait's former items went: the parameters' trait env_params! generates, and the
    # learners' task profile.
    for name, folder, what in [("TaskParams", "src/env", "generated by `env_params!`"),
                               ("Profile", "src/learn", "the learners' task profile")]:
        t2 = trait_items(root, name, folder)
        c[f"trait {name} ({what}): items"] = "-" if t2 is None else f"{sum(t2.values())} ({t2['const']} + {t2['type']} + {t2['fn']})"
    c["code lines in src/env/ importing the learners or the grid"] = str(env_imports(root))
    for h in HYPER:
        c[f"declarations of `{h}`"] = str(len(declarations(root, h)))
    fp = footprint(root)
    c["files outside a task's folder naming it (max over tasks)"] = f"{max(fp.values())} ({max(fp, key=fp.get)})"
    c["files outside Mountain Car's folder naming its module"] = str(fp.get("mountaincar", 0))
    pf = python_footprint(root)
    c["Python modules naming a task (max over tasks)"] = f"{max(pf.values())} ({max(pf, key=pf.get)})"
    over = [f for f in fns if f[2] > 80]
    c["non-test functions over 80 lines / over 120"] = f"{len(over)} / {sum(1 for f in fns if f[2] > 120)}"
    c["of those over 80, with a comment saying why they are one piece"] = str(sum(1 for f in over if f[3]))
    big = [(n, f) for n, f in largest(root, 50) if n > 800 and f not in KERNELS]
    c["files over 800 lines (the two kernels aside)"] = str(len(big))
    c["largest files"] = ", ".join(f"`{f}` {n}" for n, f in largest(root, 5))
    return c, over, fp


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("root", nargs="?", default=str(pathlib.Path(__file__).resolve().parent.parent))
    ap.add_argument("--before", help="a checkout of the build before")
    ap.add_argument("--out", help="write the Markdown table here")
    ap.add_argument("--list", action="store_true", help="also list the long functions and declarations")
    a = ap.parse_args()
    after, over, _ = counts(a.root)
    if a.before:
        before, _, _ = counts(a.before)
        lines = ["| count | before | after |", "|---|---|---|"]
        lines += [f"| {k} | {before[k]} | {after[k]} |" for k in after]
    else:
        lines = ["| count | value |", "|---|---|"] + [f"| {k} | {v} |" for k, v in after.items()]
    text = "\n".join(lines) + "\n"
    if a.list:
        text += "\nFunctions over 80 lines:\n\n" + "\n".join(
            f"- `{f}` `{n}` {k}" + (" (one piece, a comment says why)" if w else "")
            for f, n, k, w in sorted(over, key=lambda x: -x[2])) + "\n"
        for h in HYPER:
            text += f"\nDeclarations of `{h}`:\n\n" + "\n".join(
                f"- {p}" for p in declarations(pathlib.Path(a.root).resolve(), h)) + "\n"
    if a.out:
        pathlib.Path(a.out).write_text(text)
    sys.stdout.write(text)


if __name__ == "__main__":
    main()
