#!/usr/bin/env python3
"""Which files outside a task's folder name it (the count of files outside each new task's folder
that its addition touched): for each `src/env/<task>/`, the Rust files of the library and of the
Python binding that name its module (`<task>::`, `mod <task>`), and the Python package's modules
whose code names it, written to a CSV with the files listed. Tests, docs and fixtures are shared files by design (tests/toy_text.rs,
docs/reference/semantics.md#toy-text) and are not counted.

    python3 scripts/task_footprint.py results/toy-text/footprint.csv
"""

import csv
import pathlib
import re
import sys

ROOT = pathlib.Path(__file__).resolve().parent.parent


def python_code(text):
    """`text` without its comments, docstrings and string literals."""
    text = re.sub(r'"""[\s\S]*?"""', "", text)
    text = re.sub(r"#.*", "", text)
    return re.sub(r'"[^"\n]*"|\'[^\'\n]*\'', "", text)


def main():
    out = pathlib.Path(sys.argv[1]) if len(sys.argv) > 1 else None
    sources = sorted(p for d in ("src", "python/src") for p in (ROOT / d).rglob("*.rs"))
    rows = []
    for folder in sorted((ROOT / "src/env").iterdir()):
        if not (folder / "mod.rs").exists():
            continue
        task = folder.name
        pattern = re.compile(rf"\b{task}::|\bmod {task}\b")
        files = [str(p.relative_to(ROOT)) for p in sources
                 if folder not in p.parents and pattern.search(p.read_text())]
        # The Python package's modules whose code (comments and docstrings aside) names the task:
        # its public named classes (`CartPoleEnv`), kept for Gymnasium-style imports; a task added
        # to the registry gets generic ones and needs none (python/tests/test_registry.py).
        word = re.compile(rf"{task}", re.I)
        py = [str(p.relative_to(ROOT)) for p in sorted((ROOT / "python/ftql").glob("*.py"))
              if word.search(python_code(p.read_text()))]
        rows.append([task, len(files), " ".join(files), len(py), " ".join(py)])
    text = [["task", "files_outside", "files", "python_files", "python"]] + rows
    if out is None:
        csv.writer(sys.stdout).writerows(text)
    else:
        with open(out, "w", newline="") as fh:
            csv.writer(fh).writerows(text)


if __name__ == "__main__":
    main()
