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

No plan waits on the compiler for long: a compilation runs in a background thread
(its own ``cc`` process); :func:`compiled` waits at most :data:`COMPILE_WAIT`
seconds for it and otherwise hands back the interpreted function with the reason
(the planner's ``Plan.stats["fallback_reason"]``), warning once per process with a
:class:`setnmpc.cache.BackgroundCompileWarning` that says how to turn compilation
off. :func:`ready` gives the compiled function once the build is done, so a
caller swaps it in between plans. ``force=True`` (``kernel="compiled"``) waits
for the build. Large generated sources (over :data:`LARGE_SOURCE_BYTES`, e.g.
a polygon reward's edge method) are compiled with :data:`LARGE_CFLAGS` (``-O0``),
which gcc finishes in a fraction of the ``-O2`` time.
"""

from __future__ import annotations

import atexit
import hashlib
import os
import shutil
import subprocess
import sys
import tempfile
import threading
import time
import warnings
from pathlib import Path

import casadi as ca

from setnmpc.cache import BackgroundCompileWarning

#: Flags of the C compiler (part of the cache key).
CFLAGS = ("-O2", "-fPIC", "-shared")
#: Flags for a generated source larger than :data:`LARGE_SOURCE_BYTES`. Measured on
#: the 2.7 MB kernel of a goal + clearance reward with three polygon and half-plane
#: walls (five inputs): gcc ``-O1 -fno-var-tracking`` 211 s, ``-O0`` 31 s (``-O2``
#: outlasts the 300 s timeout).
LARGE_CFLAGS = ("-O0", "-fPIC", "-shared")
#: Generated C beyond this size is compiled with :data:`LARGE_CFLAGS`.
LARGE_SOURCE_BYTES = 500_000
#: Seconds one compilation may take before it counts as failed.
COMPILE_TIMEOUT = 300.0
#: Seconds :func:`compiled` waits for a build before it returns the interpreted
#: function and lets the build finish in the background.
COMPILE_WAIT = 3.0

_LOCK = threading.Lock()
_NOTICES: set[str] = set()
_LOADED: dict[str, ca.Function] = {}
_JOBS: dict[str, _Job] = {}
_RUNNING: set[subprocess.Popen] = set()
_WARNED: list[bool] = []


class _Job:
    """One background build of a shared library (a thread running the C compiler)."""

    def __init__(self, function: ca.Function, library: Path) -> None:
        self.function, self.library = function, library
        self.reason: str | None = None
        self.started = time.monotonic()
        self.done = threading.Event()
        self.thread = threading.Thread(target=self._run, name=f"setnmpc-cc-{library.stem}",
                                       daemon=True)
        self.thread.start()

    def _run(self) -> None:
        try:
            self.reason = _build(self.function, self.library)
        except Exception as err:  # reported as the reason, never lost
            self.reason = f"compiling the planner kernel failed: {err}"
        finally:
            self.done.set()


@atexit.register
def _stop_compilers() -> None:
    """End the compiler processes this process started that are still running."""
    with _LOCK:
        running = list(_RUNNING)
    for proc in running:
        if proc.poll() is None:
            proc.kill()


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
        with _LOCK:
            job = _JOBS.get(key)
            if job is None or (job.done.is_set() and job.reason is None
                               and not library.exists()):
                job = _JOBS[key] = _Job(function, library)
        if not job.done.wait(COMPILE_TIMEOUT + 5.0 if force else COMPILE_WAIT):
            reason = (f"the kernel {name} is compiling in the background "
                      f"({time.monotonic() - job.started:.0f} s so far); plans run "
                      "interpreted until it is ready")
            _warn_background(name)
            return function, "interpreted", reason
        if job.reason is not None:
            _notice(f"{job.reason}; the planner kernel runs interpreted (slower, same results)")
            return function, "interpreted", job.reason
    return _load(function, key, library)


def _load(function: ca.Function, key: str, library: Path
          ) -> tuple[ca.Function, str, str | None]:
    name = function.name()
    try:
        loaded = ca.external(name, str(library))
    except RuntimeError as err:
        reason = f"loading {library} failed: {str(err).splitlines()[0]}"
        _notice(f"{reason}; the planner kernel runs interpreted")
        return function, "interpreted", reason
    with _LOCK:
        _LOADED[key] = loaded
    return loaded, "compiled", None


def ready(function: ca.Function) -> ca.Function | None:
    """The compiled ``function`` if its (background) build has finished, else ``None``.

    Never waits: ``None`` while the build runs, after it failed, or when nothing
    was built for it.

    Parameters
    ----------
    function : casadi.Function
        The function handed to :func:`compiled`.

    Returns
    -------
    casadi.Function or None
        The loaded shared library.
    """
    key = function_key(function)
    with _LOCK:
        hit = _LOADED.get(key)
        job = _JOBS.get(key)
    if hit is not None:
        return hit
    if job is None or not job.done.is_set() or job.reason is not None:
        return None
    loaded, path, _ = _load(function, key, job.library)
    return loaded if path == "compiled" else None


def wait_for_builds(timeout: float | None = None) -> bool:
    """Wait for every background build of this process; whether all finished.

    Parameters
    ----------
    timeout : float, optional
        Seconds to wait for each (``None``: as long as they take).

    Returns
    -------
    bool
        ``True`` when no build is still running.
    """
    with _LOCK:
        jobs = list(_JOBS.values())
    return all(job.done.wait(timeout) for job in jobs)


def _warn_background(name: str) -> None:
    """Say once per process that a kernel compiles in the background, and how to stop it."""
    with _LOCK:
        if _WARNED:
            return
        _WARNED.append(True)
    warnings.warn(f"setnmpc: the planner kernel {name} takes a while to compile; it compiles "
                  "in the background and the plans run on the interpreted kernel (same "
                  "results, slower) until it is ready. Set SETNMPC_COMPILE=0 or use "
                  "DiscreteMaxMinPlanner(kernel='interpreted') to turn compilation off.",
                  BackgroundCompileWarning, stacklevel=4)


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
        path = os.path.join(tmp, source)
        flags = LARGE_CFLAGS if os.path.getsize(path) > LARGE_SOURCE_BYTES else CFLAGS
        partial = library.parent / f".{library.name}.{os.getpid()}.{threading.get_ident()}.tmp"
        cmd = [compiler, *flags, "-o", str(partial), path, "-lm"]
        try:
            proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                    text=True)
        except OSError as err:
            return f"compiling the planner kernel failed: {err}"
        with _LOCK:
            _RUNNING.add(proc)
        try:
            out, err_text = proc.communicate(timeout=COMPILE_TIMEOUT)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.communicate()
            return (f"compiling the planner kernel failed: {compiler} ran longer than "
                    f"{COMPILE_TIMEOUT:.0f} s")
        finally:
            with _LOCK:
                _RUNNING.discard(proc)
        if proc.returncode != 0:
            lines = (err_text or out).strip().splitlines()
            errors = [line for line in lines if "error" in line] or lines or [
                f"exit status {proc.returncode}"]
            return f"compiling the planner kernel failed: {errors[0].strip()}"
        os.replace(partial, library)
    return None
