"""The progress bar of ``wmm run`` (and later of sweeps): tqdm on stderr, in simulated seconds.

tqdm draws and throttles; this module only says what to draw: simulated time
against the run's duration, and how often where stderr is not a terminal (a log
file gets a line every 5 s of wall time instead of a redraw every 0.2 s).
"""

from __future__ import annotations

import sys
from typing import TYPE_CHECKING, TextIO

if TYPE_CHECKING:  # imported where a bar is drawn: 50 ms a ``wmm run --quiet`` does not pay
    from tqdm import tqdm

__all__ = ["ProgressBar"]


class ProgressBar:
    """``bar(t, total)`` moves a bar of simulated time ``t`` of ``total`` [s].

    Args:
        label: text before the bar (the scenario's name).
        stream: where to draw (stderr).
        interval: [s] smallest wall-clock time between redraws on a terminal.
        enabled: draw at all (False: a no-op, ``wmm run --quiet``).
    """

    def __init__(
        self,
        label: str = "",
        stream: TextIO | None = None,
        interval: float = 0.2,
        enabled: bool = True,
    ) -> None:
        self.enabled = enabled
        self._bar: tqdm | None = None
        self._label, self._stream, self._interval = label, stream, interval

    def _open(self, total: float) -> tqdm:
        from tqdm import tqdm

        stream = self._stream or sys.stderr
        tty = bool(getattr(stream, "isatty", lambda: False)())
        interval = self._interval
        return tqdm(
            total=total,
            unit="s",
            desc=self._label.rstrip(),
            file=stream if tty else _Lines(stream),
            mininterval=interval if tty else 5.0,
            bar_format="{desc} [{bar:30}] {percentage:5.1f}% t = {n:6.1f}/{total:g} s  wall "
            "{elapsed}{postfix}",
            ascii=" #",
            leave=True,
        )

    def __call__(self, t: float, total: float, force: bool = False) -> None:
        if not self.enabled:
            return
        if self._bar is None:
            self._bar = self._open(total)
        bar = self._bar
        bar.total = total
        bar.update(min(max(t, 0.0), total) - bar.n)  # tqdm redraws once its interval has passed
        if force:
            bar.refresh()

    def close(self, stopped: str | None = None) -> None:
        """Draw the last state and end the line. A bar short of its total ends with
        ``stopped``, why the run ended early (e.g. ``goal reached at t = 42.7 s``), so that
        it does not read as a stall.

        Args:
            stopped: why the run ended, or None.
        """
        if self._bar is not None:
            if stopped and self._bar.n < self._bar.total:
                self._bar.set_postfix_str(stopped, refresh=False)
            self._bar.close()
            self._bar = None


class _Lines:
    """A stream for a log file: tqdm's carriage-return redraws become lines."""

    def __init__(self, stream: TextIO) -> None:
        self._stream = stream

    def write(self, text: str) -> None:
        for line in text.replace("\r", "\n").split("\n"):
            if line.strip():
                self._stream.write(line.rstrip() + "\n")

    def flush(self) -> None:
        self._stream.flush()
