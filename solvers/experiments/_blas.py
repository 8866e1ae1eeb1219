"""One BLAS kernel for every command-line run, so a campaign's numbers do not hang on the CPU.

OpenBLAS chooses its kernels for the CPU it runs on (``DYNAMIC_ARCH``). Kernels
for different instruction sets round differently in the last bit, and a closed loop
whose planner compares rewards of nearby input sequences turns a last-bit difference
into a different input, then into a different run: seed 20089 of
``docs/results/frontier-switching`` (set_kappa 0) ends 0.23 mm closer to the wall
with the AVX2 kernels than with the generic ones, and seed 20028 of
``frontier-landmark-bias`` loses its estimate one step earlier. The command line
therefore runs with OpenBLAS's generic x86 kernel (``OPENBLAS_CORETYPE=Katmai``,
SSE only: the same instructions on every x86-64 CPU; numpy's scipy-openblas also
falls back to it when asked for ``Prescott``), with which every committed folder
reproduces. The matrices of this toolkit are a few rows wide,
where the generic kernel costs nothing measurable.

A user who sets ``OPENBLAS_CORETYPE`` keeps their choice; other architectures
(arm64) are left alone.

The tree planners break reward ties by a stated tolerance and the input set's order
(``solvers.planning._ties``), which removed one cause. What still makes a row
hang on the kernel is a threshold met exactly: the wall-following reward's heading
cap (``|φ̂ − φ_wall| > φ_max``) is reached exactly by headings summed from grid
inputs (``±2°, ±4°`` against a cap of 20°) before the first measurement moves the
centre off the grid, and round-off decides the comparison (seed 20089 of
``frontier-switching``, ``set_kappa=0``: step 4 takes another input under the
AVX2 kernels). A tolerance on that comparison makes both kernels agree but moves
committed rows (seed 135 of ``campaign-adversarial-carried``), so it waits for the folders
to be regenerated.
"""

from __future__ import annotations

import ctypes
import os
import platform
import sys

#: The environment variable OpenBLAS reads once, when it is loaded.
VARIABLE = "OPENBLAS_CORETYPE"

#: The generic x86-64 kernel the committed result folders were made with.
PINNED = "Katmai"


def needs_pinning() -> bool:
    """Whether this process should restart with :data:`PINNED`: x86-64, POSIX, unset."""
    return (VARIABLE not in os.environ and os.name == "posix"
            and platform.machine().lower() in ("x86_64", "amd64"))


def pin_blas_kernel() -> None:
    """Restart the running command with ``OPENBLAS_CORETYPE=Katmai`` when it is unset.

    OpenBLAS reads the variable when numpy loads it, which has happened by the time
    the command runs, so the process replaces itself (``os.execv``) with the same
    interpreter and arguments (``sys.orig_argv``) and the variable set; worker
    processes inherit it. Does nothing when :func:`needs_pinning` is false.
    """
    if not needs_pinning():
        return
    os.environ[VARIABLE] = PINNED
    sys.stdout.flush()
    sys.stderr.flush()
    os.execv(sys.executable, [sys.executable, *sys.orig_argv[1:]])


#: Names under which OpenBLAS builds export ``openblas_get_corename``.
_CORENAME_SYMBOLS = ("scipy_openblas_get_corename64_", "scipy_openblas_get_corename",
                     "openblas_get_corename64_", "openblas_get_corename")


def blas_kernel() -> str | None:
    """The kernel numpy's OpenBLAS runs in this process (``'Katmai'``, ``'Haswell'``, …).

    Read from the loaded library (Linux: the OpenBLAS objects in ``/proc/self/maps``,
    asked through ``openblas_get_corename``); ``None`` where that cannot be read.
    """
    import numpy.linalg  # noqa: F401  (loads numpy's OpenBLAS)
    try:
        with open("/proc/self/maps", encoding="utf-8") as maps:
            paths = sorted({line.split()[-1] for line in maps
                            if ("openblas" in line and line.rstrip().endswith(".so"))
                            or ("openblas" in line and ".so." in line)})
    except OSError:
        return None
    for path in paths:
        try:
            lib = ctypes.CDLL(path)
        except OSError:
            continue
        for symbol in _CORENAME_SYMBOLS:
            func = getattr(lib, symbol, None)
            if func is not None:
                func.restype = ctypes.c_char_p
                name = func()
                return name.decode().strip() if name else None
    return None
