"""Write the .npy fixtures of tests/cli.rs with numpy (run once; the files are committed).

tests/data/q_numpy.npy        float64 (19, 15, 3), C order: Q[p, v, a] = (p * 15 + v) * 3 + a, / 7
tests/data/q_numpy_f32.npy    the same as float32 (refused: not float64)
tests/data/q_numpy_fortran.npy the same in Fortran order (refused)
tests/data/q_numpy_40x30.npy  float64 (40, 30, 3) (refused for the tutorial grid)

Usage: python scripts/npy_fixtures.py   (needs numpy)
"""
import pathlib

import numpy as np

out = pathlib.Path(__file__).resolve().parent.parent / "tests" / "data"
q = (np.arange(19 * 15 * 3, dtype=np.float64) / 7.0).reshape(19, 15, 3)
np.save(out / "q_numpy.npy", q)
np.save(out / "q_numpy_f32.npy", q.astype(np.float32))
np.save(out / "q_numpy_fortran.npy", np.asfortranarray(q))
np.save(out / "q_numpy_40x30.npy", np.zeros((40, 30, 3)))
print("numpy", np.__version__, "wrote", sorted(p.name for p in out.glob("q_numpy*.npy")))
