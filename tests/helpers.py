"""Shared test helpers."""

from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["REPO", "TESTS", "assert_close", "fd_derivative", "free_scenario_text", "spawn_wmm"]

#: The repository's root and the tests' root folder (the test modules live one level below).
TESTS = Path(__file__).resolve().parent
REPO = TESTS.parent


def free_scenario_text(urdf: Path | str | None = None, extra: str = "") -> str:
    """A small scenario file's text: the paper's robot (or the URDF ``urdf``) from the
    origin to an end-effector target 2 m away, then ``extra`` (more top-level YAML)."""
    urdf = REPO / "urdf" / "wmm.urdf" if urdf is None else urdf
    return (
        f"robot:\n  urdf: {urdf}\nstart:\n  platform: [0.0, 0.0]\n  arm: [0.0, 0.3, -1.2]\n"
        f"target:\n  ee: [2.0, 0.5, 0.6]\n{extra}"
    )


def assert_close(actual, expected, atol: float = 1e-9, rtol: float = 0.0, what: str = "") -> None:
    """Assert ``|actual - expected| <= atol + rtol |expected|`` elementwise.

    On failure, print both arrays, the worst index and the worst error.
    """
    a = np.asarray(actual, dtype=float)
    e = np.asarray(expected, dtype=float)
    if a.shape != e.shape:
        raise AssertionError(f"{what}: shape {a.shape} != expected {e.shape}")
    err = np.abs(a - e)
    tol = atol + rtol * np.abs(e)
    bad = ~(err <= tol)
    if bad.any():
        worst = np.unravel_index(np.argmax(np.where(bad, err - tol, -np.inf)), a.shape)
        with np.printoptions(precision=10, suppress=False, linewidth=140):
            raise AssertionError(
                f"{what}: {int(bad.sum())} of {a.size} entries differ beyond atol={atol:g} rtol={rtol:g}; "
                f"worst at index {tuple(int(i) for i in worst)}: actual {a[worst]!r}, expected {e[worst]!r}, "
                f"error {err[worst]:.3e}\nactual:\n{a}\nexpected:\n{e}"
            )


_CENTRAL = {
    2: (1 / 2,),
    4: (2 / 3, -1 / 12),
    6: (3 / 4, -3 / 20, 1 / 60),
    8: (4 / 5, -1 / 5, 4 / 105, -1 / 280),
}


def fd_derivative(f, x0: float = 0.0, h: float = 1e-4, order: int = 4):
    """Central finite difference of the scalar-parameter function ``f`` at ``x0``.

    Truncation error O(h^order) and round-off ~ eps |f| / h: with order 4 and
    h = 1e-3 on O(1) smooth values both are ~1e-12.
    """
    coeffs = _CENTRAL[order]
    total = 0.0
    for k, c in enumerate(coeffs, start=1):
        total = total + c * (f(x0 + k * h) - f(x0 - k * h))
    return total / h


#: The ``wmm`` program as the console script starts it (``from wmm.__main__ import run``),
#: with one line on stderr once Python's own start-up is over and wmm's Ctrl-C handler is
#: in place: a signal sent after it lands in wmm's start-up, not in the interpreter's
#: (where Python, not wmm, decides: "Fatal Python error: init_import_site").
#: SIGINT first gets Python's own handler, as in a program started from a terminal: a
#: suite started in the background (``pytest &``, ``nohup``) inherits SIGINT *ignored*, and
#: a program that starts with it ignored rightly never sees a Ctrl-C (the Ctrl-C tests
#: failed so, with the processes running on to the end, in such a run).
_BOOT = (
    "import signal, sys; signal.signal(signal.SIGINT, signal.default_int_handler); "
    "from wmm.interrupt import latch; latch.install(armed=False); "
    "sys.stderr.write('wmm-ready\\n'); sys.stderr.flush(); sys.argv[0] = 'wmm'; "
    "from wmm.__main__ import run; run()"
)


def spawn_wmm(args, **kwargs):
    """``(process, ready_time)``: ``wmm ARGS`` started, once it is ready for a Ctrl-C
    (``time.monotonic()`` of the moment); its stderr after the ready line is in
    ``process.stderr``."""
    import subprocess
    import sys
    import time

    proc = subprocess.Popen(
        [sys.executable, "-c", _BOOT, *map(str, args)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        **kwargs,
    )
    import select

    # At most 120 s for Python to start (a hung interpreter must not hang the suite).
    if not select.select([proc.stderr], [], [], 120.0)[0]:
        proc.kill()
        raise AssertionError(f"wmm printed nothing within 120 s: {proc.communicate()!r}")
    line = proc.stderr.readline()
    if line != "wmm-ready\n":
        proc.kill()
        rest = proc.communicate()[1]
        raise AssertionError(f"wmm did not start: {line!r} {rest!r}")
    return proc, time.monotonic()
