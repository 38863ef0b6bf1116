"""Task functions for the worker-pool tests (importable in spawned workers: tests/ is on
the path the pool's workers inherit)."""

from __future__ import annotations

import os
import signal
import time
from pathlib import Path


def square(payload):
    return {"x": payload["x"], "y": payload["x"] ** 2, "pid": os.getpid()}


def fail_then_work(payload):
    """Raises on its first call (a marker file remembers), then works."""
    marker = Path(payload["marker"])
    if not marker.exists():
        marker.write_text("failed once")
        raise RuntimeError("first attempt fails")
    return {"x": payload["x"]}


def always_fail(payload):
    raise ValueError(f"bad payload {payload['x']}")


def die_then_work(payload):
    """Its worker process is killed (SIGKILL) on the first call, then it works."""
    marker = Path(payload["marker"])
    if not marker.exists():
        marker.write_text("died once")
        os.kill(os.getpid(), signal.SIGKILL)
    return {"x": payload["x"]}


def nap(payload):
    time.sleep(payload["seconds"])
    return {"x": payload["x"]}


def _log_run(payload) -> None:
    """Append the run's scenario (its record, as JSON) to ``$WMM_TEST_GATE/runs.log``: one
    line per run made, in any process."""
    import json

    gate = Path(os.environ["WMM_TEST_GATE"])
    line = json.dumps(payload["scenario"], sort_keys=True)
    with (gate / "runs.log").open("a") as f:
        f.write(line + "\n")


def gated_run(payload):
    """A sweep run that says it started (``$WMM_TEST_GATE/started``) and waits for the test
    to open the gate (``$WMM_TEST_GATE/open``), then is refused at once (no simulation)."""
    gate = Path(os.environ["WMM_TEST_GATE"])
    (gate / "started").write_text(str(os.getpid()))
    deadline = time.monotonic() + 300.0  # a test that died must not leave a worker for ever
    while not (gate / "open").exists() and time.monotonic() < deadline:
        time.sleep(0.05)
    _log_run(payload)
    return {"refused": "not run (a test's gate)", "measures": {}, "log": []}
