"""The command line pins OpenBLAS's kernel so a campaign's numbers do not hang on the CPU."""

import os
import platform
import subprocess
import sys

import pytest

from solvers.experiments import _blas, cli


def test_pinning_restarts_the_same_command_with_the_generic_kernel(monkeypatch):
    calls = []
    monkeypatch.delenv(_blas.VARIABLE, raising=False)
    monkeypatch.setattr(_blas.platform, "machine", lambda: "x86_64")
    monkeypatch.setattr(_blas.os, "name", "posix")
    argv = ["python", "-m", "setnmpc", "compare", "--runs", "2"]
    monkeypatch.setattr(_blas.sys, "orig_argv", argv)
    monkeypatch.setattr(_blas.os, "execv", lambda exe, args: calls.append((exe, args)))
    _blas.pin_blas_kernel()
    assert os.environ[_blas.VARIABLE] == _blas.PINNED
    assert calls == [(sys.executable, [sys.executable, "-m", "setnmpc", "compare", "--runs", "2"])]


@pytest.mark.parametrize("case", ["user-set", "arm64", "windows"])
def test_pinning_leaves_a_users_choice_and_other_platforms_alone(monkeypatch, case):
    monkeypatch.setattr(_blas.os, "execv", lambda *a: pytest.fail("must not restart"))
    machine = "aarch64" if case == "arm64" else "x86_64"
    monkeypatch.setattr(_blas.platform, "machine", lambda: machine)
    monkeypatch.setattr(_blas.os, "name", "nt" if case == "windows" else "posix")
    if case == "user-set":
        monkeypatch.setenv(_blas.VARIABLE, "Haswell")
    else:
        monkeypatch.delenv(_blas.VARIABLE, raising=False)
    _blas.pin_blas_kernel()
    assert os.environ.get(_blas.VARIABLE) == ("Haswell" if case == "user-set" else None)


def test_main_with_arguments_never_restarts(monkeypatch, capsys):
    # called from Python (tests, notebooks) main() must not replace the process
    monkeypatch.delenv(_blas.VARIABLE, raising=False)
    monkeypatch.setattr(_blas.os, "execv", lambda *a: pytest.fail("must not restart"))
    assert cli.main(["--help"]) == 0


_PINNED_HERE = os.name == "posix" and platform.machine().lower() in ("x86_64", "amd64")


# Whatever OPENBLAS_CORETYPE this process has: the subprocesses run without it.
@pytest.mark.skipif(not _PINNED_HERE, reason="the command pins OpenBLAS's kernel on x86-64 "
                    f"POSIX only (this is {os.name} on {platform.machine()})")
@pytest.mark.skipif(_blas.blas_kernel() is None, reason="the loaded OpenBLAS does not say its "
                    "kernel (no openblas_get_corename in /proc/self/maps)")
def test_the_command_runs_with_the_generic_kernel():
    # end to end, read off the loaded OpenBLAS: a plain process runs the CPU's own
    # kernel, `python -m setnmpc` restarts itself with the generic one
    env = {k: v for k, v in os.environ.items() if k != _blas.VARIABLE}
    probe = ("from solvers.experiments._blas import blas_kernel; print(blas_kernel())")
    plain = subprocess.run([sys.executable, "-c", probe], env=env, capture_output=True,
                           text=True, check=True).stdout.strip()
    assert plain not in ("", "None")
    code = ("import sys; from solvers.experiments import cli, _blas\n"
            "import atexit; atexit.register(lambda: print('KERNEL', _blas.blas_kernel()))\n"
            "sys.exit(cli.main())\n")
    out = subprocess.run([sys.executable, "-c", code, "--help"], env=env, capture_output=True,
                         text=True, check=True).stdout
    assert "usage: setnmpc" in out
    assert out.strip().splitlines()[-1] == f"KERNEL {_blas.PINNED}"
