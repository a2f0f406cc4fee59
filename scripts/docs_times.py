#!/usr/bin/env python3
"""The times the docs state, measured: docs/guide/times.csv.

    python3 scripts/docs_times.py                 # time every command, write docs/guide/times.csv
    python3 scripts/docs_times.py --only run-first table3-200
    python3 scripts/docs_times.py --setup         # also the install and the pip install (minutes, network for pip)
    python3 scripts/docs_times.py --check         # time again; exit 1 if one is off by more than FACTOR

Each command runs as a reader runs it: from the root of a clone, here a fresh folder with the
repository's studies/, results/ and scripts/ linked in (as tests/docs.rs runs the docs), with
target/release/ftql first on the PATH, on an otherwise idle machine. The setup commands run in a
fresh `git clone` of this checkout. A time the docs state is tied to its row here
(`<!--=about(TM.median('seconds', id='...'), 0.5)-->`, scripts/check_claims.py), and
tests/docs.rs checks that every command of the file is still written in the docs, so that a
changed command cannot keep an old time. `--check` is not a test: timing belongs to benchmarks
(docs/guide/speed.md); run it after a change that could move a time, on an idle machine.
"""
from __future__ import annotations

import argparse
import csv
import datetime
import os
import pathlib
import platform
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
OUT = ROOT / "docs" / "guide" / "times.csv"
# A fresh measurement more than this factor from the committed one, either way, fails --check.
FACTOR = 3.0

# (id, command): what the docs show, word for word.
COMMANDS = [
    ("run-first", "ftql run --seed 1"),
    ("run-ftql-100", "ftql run --algo ftql --k 10 --seeds 100"),
    ("table3-200", "ftql table3 --seeds 200 --out t3"),
    ("study-recovery-20", "ftql study --config studies/recovery.toml --seeds 20 --out recovery"),
    ("solve-frozenlake", "ftql solve --env frozenlake --out qstar.npy"),
    ("toy-frozenlake-100", "ftql run --env frozenlake --seeds 100"),
    ("table3-default", "ftql table3"),
    ("dqn-zoo-mountaincar", "ftql run --algo dqn --preset zoo --seed 1 --out dqn.csv"),
    ("dqn-zoo-cartpole", "ftql run --env cartpole --algo dqn --preset zoo --save-model m.safetensors"),
    ("dueling-small", "ftql run --algo dueling-dqn --net 64,64 --lr 1e-3 --total-steps 50000 --obs-scale unit"),
    ("bench-default", "ftql bench"),
]
# A number the docs also state, read off a command's output: (id -> pattern, its last match).
RESULTS = {"dueling-small": r"success rate ([0-9.]+)%"}
# Run in a fresh clone: (id, command).
SETUP = [
    ("install", "cargo install --locked --path ."),
    ("pip-install", 'python3 -m venv .venv && .venv/bin/pip install "./python[test]"'),
]


def machine() -> str:
    cpu = next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")), platform.machine())
    return f"{cpu}, {os.cpu_count()} cores"


def time_in(cmd: str, cwd: pathlib.Path, env: dict) -> tuple[float, str]:
    """The command's wall time, and its standard output."""
    start = time.perf_counter()
    r = subprocess.run(["bash", "-c", cmd], cwd=cwd, env=env, capture_output=True, text=True)
    took = time.perf_counter() - start
    if r.returncode != 0:
        sys.exit(f"`{cmd}` exited {r.returncode}: {r.stderr.strip()[-400:]}")
    return took, r.stdout


def measure(cmd: str, reps: int, bin_dir: pathlib.Path) -> tuple[float, str]:
    env = dict(os.environ, PATH=f"{bin_dir}:{os.environ['PATH']}")
    took, out = [], ""
    for _ in range(reps):
        with tempfile.TemporaryDirectory() as d:
            for sub in ("studies", "results", "scripts"):
                os.symlink(ROOT / sub, pathlib.Path(d) / sub)
            t, out = time_in(cmd, pathlib.Path(d), env)
            took.append(t)
    return statistics.median(took), out


def measure_setup(cmd: str) -> tuple[float, str]:
    with tempfile.TemporaryDirectory() as d:
        clone = pathlib.Path(d) / "ftql"
        subprocess.run(["git", "clone", "-q", str(ROOT), str(clone)], check=True)
        # The install goes to the temporary folder, not to the user's ~/.cargo/bin.
        env = dict(os.environ, CARGO_INSTALL_ROOT=str(pathlib.Path(d) / "cargo-root"))
        env.pop("CARGO_TARGET_DIR", None)
        return time_in(cmd, clone, env)


def read() -> dict[str, dict]:
    if not OUT.exists():
        return {}
    return {r["id"]: r for r in csv.DictReader(open(OUT))}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--only", nargs="+", metavar="ID", help="these rows only (the others are kept)")
    ap.add_argument("--setup", action="store_true", help="also time the install and the pip install in a fresh clone")
    ap.add_argument("--reps", type=int, default=3, help="repetitions of each command; the median is kept (default 3)")
    ap.add_argument("--check", action="store_true", help=f"time again and compare, within a factor of {FACTOR:g}")
    ap.add_argument("--bin", default=str(ROOT / "target" / "release"), help="the folder of the ftql to time")
    a = ap.parse_args()
    rows = read()
    todo = [(i, c, False) for i, c in COMMANDS] + [(i, c, True) for i, c in SETUP if a.setup]
    if a.only:
        todo = [t for t in todo if t[0] in a.only]
    today = datetime.date.today().isoformat()
    off = []
    for ident, cmd, setup in todo:
        secs, out = measure_setup(cmd) if setup else measure(cmd, a.reps, pathlib.Path(a.bin))
        found = re.findall(RESULTS[ident], out) if ident in RESULTS else []
        print(f"{ident:24} {secs:9.2f} s  {cmd}", flush=True)
        if a.check:
            was = float(rows[ident]["seconds"]) if ident in rows else None
            if was is None or not (was / FACTOR <= secs <= was * FACTOR):
                off.append(f"{ident}: {secs:.2f} s now, {was} s committed")
            continue
        rows[ident] = {"id": ident, "command": cmd, "seconds": f"{secs:.2f}", "reps": 1 if setup else a.reps,
                       "result": found[-1] if found else "", "machine": machine(), "date": today}
    if a.check:
        for o in off:
            print("OFF", o, file=sys.stderr)
        return 1 if off else 0
    order = [i for i, _ in COMMANDS + SETUP]
    with open(OUT, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=["id", "command", "seconds", "reps", "result", "machine", "date"])
        w.writeheader()
        for ident in sorted(rows, key=lambda i: order.index(i) if i in order else len(order)):
            w.writerow(rows[ident])
    print(f"wrote {OUT.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
