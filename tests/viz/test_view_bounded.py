"""`wmm view` reads trajectory.csv a line at a time and keeps only evenly spaced rows (at
most VIEW_ROWS): a run of hundreds of thousands of samples is drawn with memory that does
not grow with its length; a file no run writes (too many rows, columns or characters on a
line) is refused by name."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from helpers import REPO, free_scenario_text
from hypothesis import given, settings
from hypothesis import strategies as st

import wmm.results.writer as writer
from wmm.cli import EXIT_OK, main
from wmm.errors import WmmError
from wmm.results import read_trajectory_csv
from wmm.viz.export import DEFAULT_FPS, DEFAULT_MAX_FRAMES
from wmm.viz.runs import VIEW_ROWS, load_results
from wmm.viz.scene import MAX_PATH_POINTS

DT = 1e-3  # [s] between the rows of the generated files
N_LONG = 300_000


def _write_rows(path: Path, header: list[str], n: int) -> None:
    """``n`` rows under ``header``: ``t = i DT``, every ``q_``/``X_``/``Xd_`` column ``i DT``
    (the row's own time, so that a kept row says which it is), zeros elsewhere."""
    fill = ["{t}" if (h == "t" or h.startswith(("q_", "X_", "Xd_"))) else "0" for h in header]
    template = ",".join(fill) + "\r\n"
    with path.open("w", newline="") as f:
        f.write(",".join(header) + "\r\n")
        f.writelines(template.format(t=repr(i * DT)) for i in range(n))


def _expected(n: int, max_rows: int) -> list[int]:
    """The rows kept: every s-th from the first, s the least power of two that leaves at
    most max_rows - 1 of them, and the last."""
    s = 1
    while math.ceil(n / s) > max_rows - 1:
        s *= 2
    rows = list(range(0, n, s))
    return rows if rows[-1] == n - 1 else [*rows, n - 1]


def test_the_page_draws_fewer_than_the_rows_kept():
    assert VIEW_ROWS // 2 >= max(DEFAULT_MAX_FRAMES, MAX_PATH_POINTS)


@settings(max_examples=200, deadline=None)
@given(n=st.integers(1, 600), max_rows=st.integers(2, 70))
def test_the_rows_kept_are_evenly_spaced_first_and_last_included(tmp_path_factory, n, max_rows):
    path = tmp_path_factory.mktemp("csv") / "trajectory.csv"
    _write_rows(path, ["t", "q_x_c", "v_w_r"], n)
    cols = read_trajectory_csv(path, max_rows=max_rows)
    rows = np.round(cols["t"] / DT).astype(int).tolist()
    assert rows == _expected(n, max_rows) and len(rows) <= max_rows
    np.testing.assert_array_equal(cols["q_x_c"], cols["t"])
    if n < max_rows:  # read whole
        full = read_trajectory_csv(path)
        assert all(np.array_equal(full[k], cols[k]) for k in full)


@pytest.fixture(scope="module")
def long_results(tmp_path_factory) -> Path:
    """A real results folder whose trajectory.csv is replaced by N_LONG rows (5 min of
    samples at 1 kHz) under the real header."""
    folder = tmp_path_factory.mktemp("view_long")
    scenario = folder / "s.yaml"
    scenario.write_text(free_scenario_text(extra="outputs: {plots: false}\n"))
    out = folder / "r"
    assert main(["run", str(scenario), "--out", str(out), "--quiet", "--duration", "0.2"]) == 1
    csv_path = out / "trajectory.csv"
    header = csv_path.read_text().splitlines()[0].split(",")
    _write_rows(csv_path, header, N_LONG)
    return out


def test_a_long_run_is_read_with_bounded_memory(long_results):
    """In a process of its own: the high-water mark of its memory rises by a few MB
    reading 300,000 rows (the whole file parsed took about 2 KB a row)."""
    code = (
        "import resource, sys; from wmm.results import read_trajectory_csv; "
        "from wmm.viz.runs import VIEW_ROWS; "
        "before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss; "
        "cols = read_trajectory_csv(sys.argv[1], max_rows=VIEW_ROWS); "
        "after = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss; "
        "print(len(cols['t']), len(cols), after - before)"
    )
    proc = subprocess.run(
        [sys.executable, "-c", code, str(long_results / "trajectory.csv")],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=REPO,
    )
    assert proc.returncode == 0, proc.stderr
    rows, columns, grown_kb = map(int, proc.stdout.split())
    assert rows == len(_expected(N_LONG, VIEW_ROWS))
    bound_kb = (VIEW_ROWS * columns * 8 + writer.MAX_LINE) // 1024 + 30_000
    assert grown_kb < bound_kb, (grown_kb, bound_kb)


def test_the_frames_of_a_long_run_are_at_their_times(long_results, tmp_path):
    run = load_results(long_results)
    t = run.recording.t
    rows = np.round(t / DT).astype(int)
    assert rows.tolist() == _expected(N_LONG, VIEW_ROWS)
    np.testing.assert_array_equal(run.recording.q[:, 0], t)  # each kept row is whole
    stride = int(rows[1] - rows[0])
    idx, fps = run.recording.frames()
    duration = (N_LONG - 1) * DT
    k = min(DEFAULT_MAX_FRAMES, math.ceil(duration * DEFAULT_FPS - 1e-9) + 1)
    assert len(idx) == k  # as many frames as from every row: the first and last are kept
    wanted = duration * np.arange(k) / (k - 1)
    assert np.max(np.abs(t[idx] - wanted)) <= 0.5 * stride * DT + 1e-9
    assert fps == pytest.approx((k - 1) / duration)
    page = tmp_path / "long.html"
    assert main(["view", str(long_results), "--html", str(page)]) == EXIT_OK
    assert page.stat().st_size < 50e6


@pytest.mark.parametrize(
    "content, words",
    [
        ("t,x\n" + '1,"2"\n', ":2: a quoted cell"),
        ("t," + ",".join(f"c{i}" for i in range(writer.MAX_COLUMNS)) + "\n", "1001 columns"),
        ("t,x\n1," + "9" * (writer.MAX_LINE + 5) + "\n", ":2: a line longer than"),
        ("t" * (writer.MAX_LINE + 5), ":1: a line longer than"),
        ("t,x\n1,2\n3\n", ":3: 1 cells, the header has 2"),
        ("t,x\n1,zz\n", ":2: 'zz' is not a number"),
        ("t,x\n1,\xff\n".encode("latin-1"), "codec can't decode"),
        ("", "is empty"),
    ],
)
def test_a_file_no_run_writes_is_refused_by_name(tmp_path, content, words):
    path = tmp_path / "trajectory.csv"
    if isinstance(content, bytes):
        path.write_bytes(content)
    else:
        path.write_text(content)
    for max_rows in (None, VIEW_ROWS):
        with pytest.raises(WmmError) as info:
            read_trajectory_csv(path, max_rows=max_rows)
        assert words in str(info.value) and str(path) in str(info.value)


def test_more_rows_than_a_run_records_are_refused(tmp_path, monkeypatch):
    monkeypatch.setattr(writer, "MAX_ROWS", 50)
    path = tmp_path / "trajectory.csv"
    _write_rows(path, ["t", "q_x_c"], 51)
    with pytest.raises(WmmError, match="more than 50 rows: not a trajectory.csv of wmm"):
        read_trajectory_csv(path, max_rows=10)
    _write_rows(path, ["t", "q_x_c"], 50)
    assert len(read_trajectory_csv(path)["t"]) == 50
