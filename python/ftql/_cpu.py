"""The start-up CPU check, before any of the extension's vectorised code runs."""

from __future__ import annotations

def check() -> None:
    """ImportError, not SIGILL, when this build of ftql uses CPU features this CPU lacks.

    A wheel built with ``-C target-cpu=native`` on an AVX-512 machine would crash an older CPU at
    its first AVX-512 instruction. The check is baseline C inside the extension (ftql's
    ``src/cpu.c``): ``ctypes`` loads the extension's file and calls it before Python runs any of
    the extension's vectorised code, so it runs on any x86-64 CPU.
    """
    import ctypes
    import importlib.machinery
    import os
    import platform

    if platform.machine().lower() not in ("x86_64", "amd64"):
        return
    here = os.path.dirname(os.path.abspath(__file__))
    paths = [os.path.join(here, "_core" + s) for s in importlib.machinery.EXTENSION_SUFFIXES]
    path = next((p for p in paths if os.path.exists(p)), None)
    if path is None:
        return  # the import below names what is missing
    lib = ctypes.CDLL(path)
    lib.ftql_py_cpu_missing.argtypes = [ctypes.c_char_p, ctypes.c_size_t]
    lib.ftql_py_cpu_missing.restype = ctypes.c_size_t
    lib.ftql_py_cpu_advice.restype = ctypes.c_char_p
    names = ctypes.create_string_buffer(512)
    if lib.ftql_py_cpu_missing(names, len(names)):
        raise ImportError(f"ftql: this CPU lacks {names.value.decode()}"
                          f"{lib.ftql_py_cpu_advice().decode()}")
