"""The BLAS kernels under NumPy: pin them before NumPy loads, and name the ones in use.

NumPy's wheels ship OpenBLAS built for many CPUs at once (``DYNAMIC_ARCH``). When the library
loads, it picks the kernels of the CPU it finds: ``Haswell`` on an AVX2 machine, ``SkylakeX`` on
one with AVX-512, and so on. Their matrix products sum in different orders, so two machines can
disagree in the last bits of the same computation. A contact decided at a groove edge then goes
either way, and a sweep cell can change (``0A2EB9``'s DMP seated 6/7 on an earlier host and 5/7
on later ones, with the same code). Measured on one host: the force task of ``0A2EB9`` run with
``OPENBLAS_CORETYPE=Sandybridge`` and with ``Haswell`` wrote different bytes into all five method
files.

Several threads change the summation order from run to run as well, so one thread is pinned too.

A NumPy built on Intel's MKL (some conda channels) dispatches by CPU in the same way; there
:func:`pin_before_numpy` asks for MKL's conditional numerical reproducibility with the code path
that every x86-64 CPU runs (``MKL_CBWR=COMPATIBLE``), and one thread. Its results still differ from
OpenBLAS's, which is why the kernels' name is part of every result's key.

:func:`pin_before_numpy` only has an effect before NumPy is imported. The ``poempel`` command, the
sweep benchmark and the scripts that compute results call it first thing; a script that imports
NumPy itself keeps whatever it set up. A ``OPENBLAS_CORETYPE`` already in the environment is respected.
:func:`kernel` names the kernels in use, and the results record it
(:func:`poempel_sim.experiments.sources.code_version`).

This module must not import NumPy at module level.
"""
from __future__ import annotations

import functools
import os
import platform
import sys
from pathlib import Path

#: The OpenBLAS core pinned on x86-64 CPUs with AVX2 and FMA: the newest kernel set that every
#: such CPU runs (Intel since 2013, AMD since 2015); the one the documented results were made with.
PINNED_CORE = "Haswell"

#: MKL's reproducible code path on x86-64: the one every Intel and AMD CPU runs (MKL's
#: "conditional numerical reproducibility"; AVX2's branch would still differ on AMD CPUs).
MKL_BRANCH = "COMPATIBLE"

_CORENAME_SYMBOLS = ("scipy_openblas_get_corename64_", "scipy_openblas_get_corename",
                     "openblas_get_corename64_", "openblas_get_corename")


def cpu_flags(cpuinfo: str | Path = "/proc/cpuinfo") -> set[str] | None:
    """The CPU's feature flags from Linux's ``/proc/cpuinfo`` (first processor), or None when the
    file cannot be read (another operating system)."""
    try:
        text = Path(cpuinfo).read_text(errors="replace")
    except OSError:
        return None
    for line in text.splitlines():
        key, _, value = line.partition(":")
        if key.strip() == "flags":
            return set(value.split())
    return None


def is_x86_64(machine: str | None = None) -> bool:
    """Whether ``machine`` (default: this one, ``platform.machine()``) is an x86-64 CPU."""
    return (platform.machine() if machine is None else machine).lower() in ("x86_64", "amd64")


def pinned_core(machine: str | None = None, flags: set[str] | None = None) -> str | None:
    """The OpenBLAS core to pin on this machine: :data:`PINNED_CORE` on x86-64 with AVX2 and FMA
    (known from ``/proc/cpuinfo``), else None (detection is left to OpenBLAS: an older CPU cannot
    run those kernels, and other architectures have other kernel names)."""
    if not is_x86_64(machine):
        return None
    flags = cpu_flags() if flags is None else flags
    if flags is None or not {"avx2", "fma"} <= flags:
        return None
    return PINNED_CORE


def pin_before_numpy() -> bool:
    """Set ``OPENBLAS_NUM_THREADS``, ``MKL_NUM_THREADS``, ``OMP_NUM_THREADS`` (1),
    ``OPENBLAS_CORETYPE`` (:func:`pinned_core`) and, on x86-64, ``MKL_CBWR`` (:data:`MKL_BRANCH`),
    each only where the environment does not already set it, and only when NumPy is not loaded
    yet. Child processes inherit the environment, so sweep workers use the same kernels as their
    parent.

    Returns
    -------
    bool
        Whether the environment was set (False: NumPy was already loaded; nothing changed).
    """
    if "numpy" in sys.modules:
        return False
    for threads in ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "OMP_NUM_THREADS"):
        os.environ.setdefault(threads, "1")
    if is_x86_64():
        os.environ.setdefault("MKL_CBWR", MKL_BRANCH)
    core = pinned_core()
    if core is not None:
        os.environ.setdefault("OPENBLAS_CORETYPE", core)
    return True


def libraries_in_maps(maps: str, fragment: str = "openblas") -> list[Path]:
    """The libraries whose file name contains ``fragment`` (any case) mapped into a process, from
    the text of Linux's ``/proc/<pid>/maps`` (each once, in the order they appear)."""
    seen: dict[str, None] = {}
    for line in maps.splitlines():
        fields = line.split(maxsplit=5)
        if len(fields) == 6 and fragment.lower() in Path(fields[5]).name.lower():
            seen.setdefault(fields[5].strip(), None)
    return [Path(p) for p in seen]


def _mkl_kernel(libraries: list[Path]) -> str | None:
    """``"MKL <version> (MKL_CBWR=<branch>)"`` when one of ``libraries`` is an MKL runtime that
    names its version, else None. The branch is the one MKL read from the environment at load."""
    import ctypes

    for lib_path in libraries:
        try:
            lib = ctypes.CDLL(str(lib_path))
            get = lib.MKL_Get_Version_String
        except (OSError, AttributeError):
            continue
        buf = ctypes.create_string_buffer(256)
        get(buf, ctypes.c_int(len(buf)))
        version = buf.value.decode(errors="replace").strip() or "(version unknown)"
        return f"MKL {version} (MKL_CBWR={os.environ.get('MKL_CBWR', 'AUTO')})"
    return None


@functools.lru_cache(maxsize=1)
def kernel() -> str:
    """The BLAS kernels NumPy runs on, e.g. ``"OpenBLAS Haswell"`` or, for an MKL build,
    ``"MKL <version> (MKL_CBWR=COMPATIBLE)"``; ``"unknown"`` when NumPy's BLAS cannot be asked
    (another BLAS, or a wheel laid out differently). Imports NumPy."""
    import ctypes

    import numpy

    root = Path(numpy.__file__).resolve().parent
    candidates = sorted([*root.parent.glob("numpy.libs/*openblas*"), *root.glob(".dylibs/*openblas*")])
    try:  # a BLAS outside the wheel (conda, a distribution's package): the ones loaded, on Linux
        maps = Path("/proc/self/maps").read_text(errors="replace")
    except OSError:
        maps = ""
    candidates += libraries_in_maps(maps, "openblas")
    for lib_path in candidates:
        try:
            lib = ctypes.CDLL(str(lib_path))  # already loaded by NumPy: the same library, not a copy
        except OSError:
            continue
        for symbol in _CORENAME_SYMBOLS:
            fn = getattr(lib, symbol, None)
            if fn is not None:
                fn.restype = ctypes.c_char_p
                name = fn()
                return f"OpenBLAS {name.decode(errors='replace').strip()}" if name else "OpenBLAS"
    return _mkl_kernel(libraries_in_maps(maps, "mkl_rt")) or "unknown"
