"""A one-line progress bar on a text stream (no dependency)."""

from __future__ import annotations

import sys
import time
from typing import TextIO


def _clock(seconds: float) -> str:
    minutes, secs = divmod(round(seconds), 60)
    hours, minutes = divmod(minutes, 60)
    return f"{hours}:{minutes:02d}:{secs:02d}" if hours else f"{minutes}:{secs:02d}"


class Progress:
    """Count finished items and show ``label  done/total [####----] pct elapsed, left``.

    On a terminal the line is redrawn in place; on any other stream (a log file,
    a CI console) a line is written at each tenth of the total, so logs stay short.

    Parameters
    ----------
    total : int
        Number of items.
    done : int
        Items already finished before this session (e.g. resumed runs); they count
        towards the bar but not towards the time estimate.
    label : str
        Text before the counter.
    stream : TextIO, optional
        Where to write (default ``sys.stderr``).
    enabled : bool
        ``False`` writes nothing.
    """

    width = 24
    """Characters of the bar."""

    def __init__(self, total: int, done: int = 0, label: str = "",
                 stream: TextIO | None = None, enabled: bool = True) -> None:
        self.total = max(int(total), 0)
        self.done = int(done)
        self.label = label
        self.stream = sys.stderr if stream is None else stream
        self.enabled = enabled
        self._start_done = self.done
        self._start = time.perf_counter()
        self._tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self._last_tenth = -1
        self._render()

    def advance(self, count: int = 1) -> None:
        """Mark ``count`` more items finished and redraw."""
        self.done += count
        self._render()

    def close(self) -> None:
        """End the line (on a terminal)."""
        if self.enabled and self._tty:
            self.stream.write("\n")
            self.stream.flush()

    def line(self) -> str:
        """The current progress line."""
        fraction = self.done / self.total if self.total else 1.0
        filled = round(self.width * fraction)
        elapsed = time.perf_counter() - self._start
        text = (f"{self.label}  {self.done}/{self.total} "
                f"[{'#' * filled}{'-' * (self.width - filled)}] {100 * fraction:3.0f}% "
                f"{_clock(elapsed)}")
        new = self.done - self._start_done
        if 0 < new and self.done < self.total:
            text += f", ~{_clock(elapsed / new * (self.total - self.done))} left"
        return text

    def _render(self) -> None:
        if not self.enabled:
            return
        if self._tty:
            self.stream.write("\r" + self.line() + "\033[K")
        else:
            tenth = 10 * self.done // self.total if self.total else 10
            if tenth == self._last_tenth:
                return
            self._last_tenth = tenth
            self.stream.write(self.line() + "\n")
        self.stream.flush()
