"""The shipped scenarios' runs (``python -m wmm run``, one process each), started in the
background as soon as the session's tests are collected (tests/conftest.py), so that they
run on the cores the rest of the suite leaves idle (most tests use one core), and are done
by the time tests/scenario/test_scenarios.py asks for them.

While the suite runs, ``cores - 1`` runs go at once; a test that waits for the results
adds one more (its own process is then idle), so on its own the module's tests still use
every core. A run that ends badly writes its stderr, shown with the failing test's
output. :meth:`ShippedRuns.close` (at the session's end) kills what still runs and removes
the runs' folder.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
import threading
from collections import deque
from pathlib import Path

from helpers import REPO

SCENARIOS = sorted((REPO / "scenarios").glob("*.yaml"))


def with_reference_integrator(path: Path, copy: Path) -> Path:
    """A copy of the scenario file ``path`` at ``copy`` with ``simulation: {integrator:
    reference}``, the GA's wall-clock budget out of reach and its URDF path made absolute."""
    import yaml

    data = yaml.safe_load(path.read_text())
    data["robot"]["urdf"] = str((path.parent / data["robot"]["urdf"]).resolve())
    data.setdefault("simulation", {})["integrator"] = "reference"
    data.setdefault("ga", {})["time_budget"] = 3600.0  # see _without_the_ga_clock
    copy.write_text(yaml.safe_dump(data, sort_keys=False))
    return copy


class ShippedRuns:
    """Each shipped scenario, run once through the command line; the paper's with
    ``simulation: {integrator: reference}`` (the digest test checks it
    against the stored results, which are that integrator's), the others with the default
    integrator."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._root: Path | None = None
        self._jobs: dict[str, tuple[list[str], Path]] = {}
        self._pending: deque[str] = deque()
        self._done: dict[str, tuple[int, Path]] = {}
        self._procs: list[subprocess.Popen] = []
        self._threads: list[threading.Thread] = []
        self._closed = False
        #: The environment the runs get, taken once before any test runs: a run must not
        #: see a variable a test sets meanwhile (monkeypatch's), and a
        #: process started with the environment inherited reads the C ``environ`` while the
        #: main thread may change it (a run failed to start, "[Errno 14] Bad address").
        self._env: dict[str, str] = {}

    def _prepare(self) -> None:
        if self._root is not None:
            return
        self._env = dict(os.environ)
        self._root = Path(tempfile.mkdtemp(prefix="wmm-shipped-runs-"))
        for path in SCENARIOS:
            d = self._root / path.stem / "results"
            d.parent.mkdir()
            env = None
            if path.stem == "imece2014":
                path = with_reference_integrator(path, d.parent / "imece2014.yaml")
            argv = [sys.executable, "-m", "wmm", "run", str(path), "--out", str(d), "--quiet"]
            self._jobs[path.stem] = (argv, d, env)
        # The longest first: the paper's, on the reference integrator.
        self._pending.extend(sorted(self._jobs, key=lambda stem: stem != "imece2014"))

    def _worker(self) -> None:
        while True:
            with self._lock:
                if self._closed or not self._pending:
                    return
                stem = self._pending.popleft()
                argv, d, env = self._jobs[stem]
                proc = subprocess.Popen(
                    argv,
                    stdout=subprocess.PIPE,
                    stderr=subprocess.PIPE,
                    text=True,
                    env={**self._env, **(env or {})},
                )
                self._procs.append(proc)
            try:
                _, stderr = proc.communicate(timeout=3600)
            except subprocess.TimeoutExpired:
                proc.kill()
                _, stderr = proc.communicate()
            if proc.returncode != 0:  # shown with the failing test's output
                sys.stderr.write(f"wmm run {stem}: exit {proc.returncode}\n{stderr}")
            with self._lock:
                self._done[stem] = (proc.returncode, d)

    def start(self, workers: int) -> None:
        """Start ``workers`` more threads, each running pending runs one after another."""
        with self._lock:
            self._prepare()
        for _ in range(max(0, workers)):
            t = threading.Thread(target=self._worker, name="shipped-runs", daemon=True)
            t.start()
            self._threads.append(t)

    def start_in_background(self) -> None:
        """The runs beside the suite: on the cores it leaves idle (at least one)."""
        self.start(max(1, (os.cpu_count() or 1) - 1))

    def results(self) -> dict[str, tuple[int, Path]]:
        """``{stem: (exit code, results folder)}`` once every run has ended; the caller's
        process is idle meanwhile, so one more run goes at once."""
        self.start(1)
        for t in list(self._threads):
            t.join()
        with self._lock:
            return dict(self._done)

    def close(self) -> None:
        """Kill what still runs and remove the runs' folder."""
        with self._lock:
            self._closed = True
            procs = list(self._procs)
        for proc in procs:
            if proc.poll() is None:
                proc.kill()
        for t in self._threads:
            t.join(timeout=30)
        if self._root is not None:
            shutil.rmtree(self._root, ignore_errors=True)


#: The session's runs (tests/conftest.py starts them; the ``runs`` fixture waits for them).
RUNS = ShippedRuns()
