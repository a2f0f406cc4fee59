"""The import-time CPU check: a build for another CPU raises ImportError naming what this CPU lacks,
instead of crashing with SIGILL (ftql's src/cpu.c, called through ctypes by ftql/_cpu.py at import)."""

import os
import shutil
import subprocess
import sys

import pytest

import ftql

# What qemu-user's CPU models have of the features ftql's check knows (x86-64-v2 and v3).
NEHALEM = {"sse3", "cmpxchg16b", "lahfsahf", "ssse3", "sse4.1", "sse4.2", "popcnt"}
HASWELL = NEHALEM | {"pclmulqdq", "fma", "movbe", "aes", "xsave", "avx", "f16c", "rdrand", "bmi1",
                     "avx2", "bmi2", "lzcnt", "xsaveopt"}


def test_this_build_names_what_it_was_compiled_for():
    features = ftql._core.cpu_features()
    assert "sse2" not in features  # the baseline is not listed
    assert len(set(features)) == len(features)


@pytest.mark.parametrize("cpu,has", [("Haswell", HASWELL), ("Nehalem", NEHALEM)])
def test_an_older_cpu_gets_importerror_not_sigill(cpu, has):
    qemu = shutil.which("qemu-x86_64")
    if qemu is None:
        assert "CI" not in os.environ, "CI installs qemu-user (.ci/run)"
        pytest.skip("qemu-x86_64 is not installed (apt-get install qemu-user)")
    code = "import ftql; print('imported', ftql.__version__)"
    o = subprocess.run([qemu, "-cpu", cpu, sys.executable, "-c", code], capture_output=True, text=True,
                       timeout=600)
    beyond = [f for f in ftql._core.cpu_features() if f not in has]
    if not beyond:
        assert o.returncode == 0, o.stderr
        assert "imported" in o.stdout
    else:
        assert o.returncode == 1, (o.returncode, o.stderr[-2000:])
        last = o.stderr.strip().splitlines()[-1]
        assert last.startswith(f"ImportError: ftql: this CPU lacks {', '.join(beyond)}:"), last
        assert "x86-64-v3" in last
