"""Files of a results folder: atomic writes and the folder's lock.

``write_atomic`` writes a whole file or nothing (a reader never sees half of
``summary.json``); ``campaign_lock`` keeps two campaigns out of one folder.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from setnmpc.errors import InvalidInputError


def write_atomic(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file and an atomic rename.

    Parameters
    ----------
    path : Path
        The file written (its folder must exist).
    text : str
        Its new content (UTF-8).
    """
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, path)


@contextmanager
def campaign_lock(out: Path) -> Iterator[None]:
    """``out/.lock`` with this process's id: a second campaign on ``out`` is refused.

    A lock left by a process that no longer runs (a SIGKILL) is taken over.

    Raises
    ------
    InvalidInputError
        When a live process holds the lock.
    """
    path = out / ".lock"
    for _ in range(2):
        try:
            fd = os.open(path, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
        except FileExistsError:
            try:
                owner = int(path.read_text().strip() or "0")
            except (OSError, ValueError):
                owner = 0
            if owner > 0 and _alive(owner):
                raise InvalidInputError(f"{out} is in use by another campaign (process {owner}); "
                                        "wait for it or use another directory",
                                        argument="out_dir") from None
            path.unlink(missing_ok=True)
            continue
        with os.fdopen(fd, "w") as handle:
            handle.write(str(os.getpid()))
        break
    try:
        yield
    finally:
        path.unlink(missing_ok=True)


def _alive(pid: int) -> bool:
    """Whether process ``pid`` runs (``kill(pid, 0)``)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True
