"""Compile CasADi functions to C once and keep the shared library on disk.

A planner kernel is generated with CasADi's C code generation, compiled with the
system C compiler into a shared library and loaded with :func:`casadi.external`.
The library is stored outside the repository, in ``$SETNMPC_CACHE_DIR`` if set,
else ``$XDG_CACHE_HOME/setnmpc``, else ``~/.cache/setnmpc``, under a key of the
function's serialized expression graph, the CasADi version and the compiler flags,
so a second process (or a campaign worker) loads it in milliseconds.

Without a compiler, or when compilation fails, the interpreted function is used
and a one-line notice is printed once per process (to stderr). ``SETNMPC_COMPILE=0``
turns compilation off (the test suite does that; its compiled-path tests ask for
compilation explicitly).
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import sys
import tempfile
import threading
from pathlib import Path

import casadi as ca

#: Flags of the C compiler (part of the cache key).
CFLAGS = ("-O2", "-fPIC", "-shared")
#: Seconds one compilation may take before it counts as failed.
COMPILE_TIMEOUT = 300.0

_LOCK = threading.Lock()
_NOTICES: set[str] = set()
_LOADED: dict[str, ca.Function] = {}


def cache_dir() -> Path:
    """Where compiled kernels are kept (see the module docstring)."""
    env = os.environ.get("SETNMPC_CACHE_DIR")
    if env:
        return Path(env)
    xdg = os.environ.get("XDG_CACHE_HOME")
    base = Path(xdg) if xdg else Path.home() / ".cache"
    return base / "setnmpc"


def compilation_enabled() -> bool:
    """``False`` when ``SETNMPC_COMPILE`` is ``0``, ``false`` or ``no``."""
    return os.environ.get("SETNMPC_COMPILE", "1").strip().lower() not in ("0", "false", "no")


def find_compiler() -> str | None:
    """Path of the C compiler (``$CC``, else ``cc`` or ``gcc``), or ``None``."""
    for name in (os.environ.get("CC"), "cc", "gcc"):
        if name:
            path = shutil.which(name)
            if path:
                return path
    return None


def _notice(message: str) -> None:
    with _LOCK:
        if message in _NOTICES:
            return
        _NOTICES.add(message)
    print(f"setnmpc: {message}", file=sys.stderr)


def function_key(function: ca.Function) -> str:
    """Hash of the expression graph, the CasADi version and the compiler flags."""
    digest = hashlib.sha256()
    digest.update(function.serialize().encode())
    digest.update(ca.__version__.encode())  # type: ignore[attr-defined]  # not in casadi's stubs
    digest.update(" ".join(CFLAGS).encode())
    return digest.hexdigest()[:24]


def compiled(function: ca.Function, force: bool = False
             ) -> tuple[ca.Function, str, str | None]:
    """The compiled ``function`` if possible, else the function itself.

    ``force`` compiles even when ``SETNMPC_COMPILE=0``.

    Returns
    -------
    function : casadi.Function
        The loaded shared library, or ``function`` unchanged.
    path : {"compiled", "interpreted"}
    reason : str or None
        Why the interpreted function is used (``None`` when compiled).
    """
    if not force and not compilation_enabled():
        return function, "interpreted", "compilation turned off (SETNMPC_COMPILE=0)"
    key = function_key(function)
    name = function.name()
    with _LOCK:
        hit = _LOADED.get(key)
    if hit is not None:
        return hit, "compiled", None
    library = cache_dir() / f"{name}_{key}.so"
    if not library.exists():
        reason = _build(function, library)
        if reason is not None:
            _notice(f"{reason}; the planner kernel runs interpreted (slower, same results)")
            return function, "interpreted", reason
    try:
        loaded = ca.external(name, str(library))
    except RuntimeError as err:
        reason = f"loading {library} failed: {str(err).splitlines()[0]}"
        _notice(f"{reason}; the planner kernel runs interpreted")
        return function, "interpreted", reason
    with _LOCK:
        _LOADED[key] = loaded
    return loaded, "compiled", None


def _build(function: ca.Function, library: Path) -> str | None:
    """Generate C, compile it to ``library`` (atomically); the failure reason or ``None``."""
    compiler = find_compiler()
    if compiler is None:
        return "no C compiler found (set CC or install gcc)"
    try:
        library.parent.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        return f"cannot create the kernel cache {library.parent}: {err}"
    with tempfile.TemporaryDirectory(prefix="setnmpc-") as tmp:
        source = f"{library.stem}.c"
        gen = ca.CodeGenerator(source, {"with_header": False})
        gen.add(function)
        gen.generate(tmp + os.sep)
        partial = library.parent / f".{library.name}.{os.getpid()}.tmp"
        cmd = [compiler, *CFLAGS, "-o", str(partial), os.path.join(tmp, source), "-lm"]
        try:
            done = subprocess.run(cmd, capture_output=True, text=True, timeout=COMPILE_TIMEOUT,
                                  check=False)
        except (OSError, subprocess.TimeoutExpired) as err:
            return f"compiling the planner kernel failed: {err}"
        if done.returncode != 0:
            lines = (done.stderr or done.stdout).strip().splitlines()
            errors = [line for line in lines if "error" in line] or lines or [
                f"exit status {done.returncode}"]
            return f"compiling the planner kernel failed: {errors[0].strip()}"
        os.replace(partial, library)
    return None
