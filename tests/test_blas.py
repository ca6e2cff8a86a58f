"""The BLAS kernels: which core is pinned on which CPU, that the poempel command pins it before
NumPy loads, that a core the user chose is kept, and that results record the kernels."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from poempel_sim import blas
from poempel_sim.experiments.sources import code_version

CPUINFO = """processor\t: 0
vendor_id\t: AuthenticAMD
flags\t\t: fpu vme sse sse2 avx fma avx2 bmi2
processor\t: 1
flags\t\t: fpu vme sse sse2 avx fma avx2 bmi2
"""


def test_the_flags_are_read_from_cpuinfo(tmp_path):
    path = tmp_path / "cpuinfo"
    path.write_text(CPUINFO)
    assert blas.cpu_flags(path) == {"fpu", "vme", "sse", "sse2", "avx", "fma", "avx2", "bmi2"}
    assert blas.cpu_flags(tmp_path / "missing") is None


@pytest.mark.parametrize("machine, flags, core", [
    ("x86_64", {"avx", "avx2", "fma"}, "Haswell"),
    ("AMD64", {"avx", "avx2", "fma", "avx512f"}, "Haswell"),  # AVX-512 machines get the same kernels
    ("x86_64", {"avx", "fma"}, None),                        # no AVX2: OpenBLAS detects
    ("x86_64", {"avx", "avx2"}, None),
    ("aarch64", {"asimd"}, None),                            # other kernel names
])
def test_the_pinned_core_is_haswell_on_every_x86_cpu_that_runs_it(machine, flags, core):
    assert blas.pinned_core(machine, flags) == core


def test_the_loaded_openblas_is_found_in_the_process_map():
    maps = ("7f00-7f10 r--p 00000000 08:01 11 /usr/lib/x86_64-linux-gnu/libc.so.6\n"
            "7f20-7f30 r-xp 00001000 08:01 12 /opt/conda/lib/libopenblasp-r0.3.27.so\n"
            "7f30-7f40 r--p 00090000 08:01 12 /opt/conda/lib/libopenblasp-r0.3.27.so\n"
            "7f50-7f60 rw-p 00000000 00:00 0 \n"
            "7f60-7f70 r--p 00000000 08:01 13 /home/me/openblas_notes/libm.so\n")
    assert blas.libraries_in_maps(maps) == [Path("/opt/conda/lib/libopenblasp-r0.3.27.so")]
    mkl = "7f80-7f90 r-xp 00001000 08:01 14 /opt/conda/lib/libmkl_rt.so.2\n"
    assert blas.libraries_in_maps(maps + mkl, "mkl_rt") == [Path("/opt/conda/lib/libmkl_rt.so.2")]
    assert blas.libraries_in_maps(maps, "mkl_rt") == []


def _run(code: str, **env) -> str:
    clean = {k: v for k, v in os.environ.items()
             if k not in ("OPENBLAS_CORETYPE", "OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_CBWR",
                          "MKL_NUM_THREADS")}
    out = subprocess.run([sys.executable, "-c", code], env={**clean, **env}, capture_output=True,
                         text=True, timeout=120, check=True)
    return out.stdout.strip()


CHECK = ("import os, poempel_sim.cli; from poempel_sim.blas import kernel; "
         "print(os.environ.get('OPENBLAS_NUM_THREADS'), kernel())")


@pytest.mark.skipif(blas.pinned_core() is None or blas.kernel() == "unknown",
                    reason="no x86-64 CPU with AVX2 and FMA, or NumPy's BLAS cannot name its kernels")
def test_the_poempel_command_pins_one_thread_and_the_haswell_kernels_before_numpy_loads():
    assert _run(CHECK) == "1 OpenBLAS Haswell"


@pytest.mark.skipif(blas.pinned_core() is None or blas.kernel() == "unknown",
                    reason="no x86-64 CPU with AVX2 and FMA, or NumPy's BLAS cannot name its kernels")
def test_a_core_set_by_the_user_is_kept():
    assert _run(CHECK, OPENBLAS_CORETYPE="Sandybridge", OPENBLAS_NUM_THREADS="2") == "2 OpenBLAS Sandybridge"


MKL_CHECK = ("import os, poempel_sim.cli; "
             "print(os.environ.get('MKL_NUM_THREADS'), os.environ.get('MKL_CBWR'))")


@pytest.mark.skipif(not blas.is_x86_64(), reason="MKL is x86-64 only")
def test_the_poempel_command_asks_an_mkl_build_for_its_reproducible_code_path():
    # the environment MKL reads when it loads (this NumPy is OpenBLAS's: the variables do nothing here)
    assert _run(MKL_CHECK) == "1 COMPATIBLE"
    assert _run(MKL_CHECK, MKL_CBWR="AVX2") == "1 AVX2"


def test_nothing_is_changed_once_numpy_is_loaded(monkeypatch):
    assert "numpy" in sys.modules  # loaded by the imports above, as in any script that uses POEMPEL
    monkeypatch.delenv("OPENBLAS_CORETYPE", raising=False)
    monkeypatch.delenv("OPENBLAS_NUM_THREADS", raising=False)
    assert blas.pin_before_numpy() is False
    assert "OPENBLAS_CORETYPE" not in os.environ and "OPENBLAS_NUM_THREADS" not in os.environ


def test_results_record_the_kernels():
    assert code_version(("poempel_sim.experiments.sweep",))["blas"] == blas.kernel()
