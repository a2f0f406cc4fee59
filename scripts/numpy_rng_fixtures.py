"""numpy's SeedSequence and PCG64 outputs for tests/numpy_random.rs (run once; committed).

For each seed: SeedSequence(seed).generate_state(4, uint64), the first 8 raw 64-bit draws of
PCG64(SeedSequence(seed)), and Generator.uniform(-0.6, -0.4) (Gymnasium's MountainCar reset).

Usage: python scripts/numpy_rng_fixtures.py   (needs numpy)
"""
import json
import pathlib

import numpy as np

seeds = list(range(0, 300)) + [
    2**31 - 1, 2**32 - 1, 2**32, 2**32 + 5, 2**63, 2**64 - 1, 2**64, 2**100 + 12345, 2**127 - 1,
    123456789, 987654321987,
]
rows = []
for s in seeds:
    ss = np.random.SeedSequence(s)
    state = [int(x) for x in ss.generate_state(4, np.uint64)]
    bg = np.random.PCG64(np.random.SeedSequence(s))
    raw = [int(x) for x in bg.random_raw(8)]
    u = float(np.random.Generator(np.random.PCG64(np.random.SeedSequence(s))).uniform(-0.6, -0.4))
    g = np.random.Generator(np.random.PCG64(np.random.SeedSequence(s)))
    seq = [float(g.uniform(-0.6, -0.4)) for _ in range(5)]
    rows.append({"seed": str(s), "state": [str(x) for x in state], "raw": [str(x) for x in raw],
                 "uniform": repr(u), "uniforms": [repr(x) for x in seq]})
out = pathlib.Path(__file__).resolve().parent.parent / "tests" / "data" / "numpy_pcg64.json"
out.write_text(json.dumps({"numpy": np.__version__, "rows": rows}, indent=1))
print("numpy", np.__version__, "wrote", len(rows), "seeds to", out)
