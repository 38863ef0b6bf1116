"""Warnings logged in worker processes, shown once by the process that started them.

A sweep's runs and a generate block's scenes run in other processes (:mod:`wmm.sweep.pool`,
:func:`wmm.scenes.generate`). What wmm logs there at ``WARNING`` or above, e.g. TIAGo's
antenna inertias (:mod:`wmm.model.urdf_info`, once per process), was printed by each worker
on the terminal it shares, once per worker and into the middle of the caller's progress bar.
Now the task collects it (:func:`captured`), returns it with its result, and the caller
logs it (:func:`replay`) through its own handlers, each message once per process.

Records travel as ``(logger name, level, message)`` tuples: plain data that pickles
wherever the result goes (a local worker's pipe, a Dask cluster).
"""

from __future__ import annotations

import contextlib
import logging
from collections.abc import Iterable, Iterator

__all__ = ["Record", "captured", "replay"]

#: ``(logger name, level, message)``.
Record = tuple[str, int, str]

#: The records :func:`replay` has logged in this process.
_SHOWN: set[Record] = set()


class _Collect(logging.Handler):
    def __init__(self, into: list[Record]) -> None:
        super().__init__(logging.WARNING)
        self.into = into

    def emit(self, record: logging.LogRecord) -> None:
        try:
            self.into.append((record.name, record.levelno, record.getMessage()))
        except Exception:  # a bad format string: logging's own reporting
            self.handleError(record)


@contextlib.contextmanager
def captured(name: str = "wmm") -> Iterator[list[Record]]:
    """Collect what ``name``'s loggers log at ``WARNING`` or above, instead of showing it.

    Yields the list the records are appended to. The logger does not propagate them
    meanwhile (the worker's own handlers, or Python's last-resort print, do not see them).
    """
    logger = logging.getLogger(name)
    records: list[Record] = []
    handler = _Collect(records)
    propagate = logger.propagate
    logger.addHandler(handler)
    logger.propagate = False
    try:
        yield records
    finally:
        logger.removeHandler(handler)
        logger.propagate = propagate


def replay(records: Iterable[Record] | None) -> int:
    """Log each record here that this process has not logged before; return how many."""
    shown = 0
    for record in records or ():
        name, level, message = record
        key = (str(name), int(level), str(message))
        if key in _SHOWN:
            continue
        _SHOWN.add(key)
        logging.getLogger(key[0]).log(key[1], "%s", key[2])
        shown += 1
    return shown
