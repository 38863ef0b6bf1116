"""A one-line text progress bar on stderr (no dependency), throttled in wall-clock time."""

from __future__ import annotations

import sys
import time
from typing import TextIO

__all__ = ["ProgressBar"]


class ProgressBar:
    """``bar(t, total)`` redraws ``[#####     ]  50% t = 50.0/100 s`` at most every ``interval`` s.

    Args:
        label: text before the bar.
        stream: where to draw (stderr).
        interval: [s] smallest wall-clock time between redraws.
        enabled: draw at all (False: a no-op, e.g. when stderr is not a terminal and
            the caller wants quiet logs).
    """

    def __init__(
        self,
        label: str = "",
        stream: TextIO | None = None,
        interval: float = 0.2,
        enabled: bool = True,
    ) -> None:
        self.label = label
        self.stream = stream or sys.stderr
        self.interval = interval
        self.enabled = enabled
        self._last = -1e9
        self._t0 = time.perf_counter()
        self._drawn = False
        self._state: tuple[float, float] | None = None
        self._tty = bool(getattr(self.stream, "isatty", lambda: False)())

    def __call__(self, t: float, total: float, force: bool = False) -> None:
        if not self.enabled:
            return
        self._state = (t, total)
        now = time.perf_counter()
        if not force and now - self._last < (self.interval if self._tty else 5.0):
            return
        self._last = now
        frac = 0.0 if total <= 0 else min(max(t / total, 0.0), 1.0)
        width = 30
        fill = round(frac * width)
        line = f"{self.label}[{'#' * fill}{' ' * (width - fill)}] {frac * 100:5.1f}% t = {t:6.1f}/{total:g} s  wall {now - self._t0:5.1f} s"
        if self._tty:
            self.stream.write("\r" + line)
        else:
            self.stream.write(line + "\n")
        self.stream.flush()
        self._drawn = True

    def close(self) -> None:
        """Draw the last state and end the line."""
        if self.enabled and self._state is not None:
            self(*self._state, force=True)
        if self.enabled and self._drawn and self._tty:
            self.stream.write("\n")
            self.stream.flush()
