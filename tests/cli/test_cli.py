"""The command line: --version, --help, info, bench; exit codes."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

import wmm
from wmm.cli import EXIT_BAD_INPUT, EXIT_OK, main


def test_version(capsys):
    assert main(["--version"]) == EXIT_OK
    assert capsys.readouterr().out.strip() == f"wmm {wmm.__version__}"


@pytest.mark.parametrize("argv", [["--help"], ["info", "--help"], ["bench", "--help"]])
def test_help(argv, capsys):
    assert main(argv) == EXIT_OK
    assert "usage: wmm" in capsys.readouterr().out


def test_no_command_prints_help(capsys):
    assert main([]) == EXIT_BAD_INPUT
    assert "usage: wmm" in capsys.readouterr().out


def test_info_paper_robot(repo, capsys):
    assert main(["info", str(repo / "urdf" / "wmm.urdf")]) == EXIT_OK
    out = capsys.readouterr().out
    assert "R = 0.1 m, b = 0.3 m, d = 0.2 m" in out
    assert "joint_1" in out and "ee_link" in out


def test_info_json_tiago(capsys):
    argv = [
        "info",
        "example-robot-data:tiago_description/robots/tiago_no_hand.urdf",
        "--ee",
        "arm_tool_link",
        "--json",
    ]
    assert main(argv) == EXIT_OK
    data = json.loads(capsys.readouterr().out)
    assert data["nv"] == 12 and data["drive"]["offset_d_m"] == pytest.approx(0.2)


def test_info_missing_file_exit_2_no_traceback(tmp_path):
    proc = subprocess.run(
        [sys.executable, "-m", "wmm", "info", str(tmp_path / "missing.urdf")],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == EXIT_BAD_INPUT
    assert "URDF file not found" in proc.stderr and "missing.urdf" in proc.stderr
    assert "Traceback" not in proc.stderr


def test_unknown_command_exit_2(capsys):
    assert main(["fly"]) == EXIT_BAD_INPUT
    assert "invalid choice" in capsys.readouterr().err


def test_bench_json_quick(capsys):
    assert main(["bench", "--quick", "--json", "--section", "model"]) == EXIT_OK
    data = json.loads(capsys.readouterr().out)
    names = {(r["robot"], r["name"]) for r in data["results"]}
    assert {
        ("wmm", "task_jacobian"),
        ("wmm", "reduced_dynamics"),
        ("tiago", "task_jacobian"),
    } <= names
    for r in data["results"]:
        assert (
            r["value"] > 0
            and r["baseline"] > 0
            and r["ratio"] == pytest.approx(r["value"] / r["baseline"])
        )


def test_bench_times_the_joint_guard(paper_robot):
    """The planning section's guard row (speed not asserted): a time per call."""
    from wmm.bench.planning import _guard_row

    row = _guard_row(paper_robot, quick=True)
    assert row.section == "planning" and row.value > 0 and row.unit == "us"
    assert row.name == "joint guard call (route guide)" and row.baseline is None


def test_bench_unknown_section(capsys):
    assert main(["bench", "--section", "nope"]) == EXIT_BAD_INPUT
    assert "unknown benchmark section" in capsys.readouterr().err


def test_scenes_generate_writes_valid_deterministic_files(tmp_path, capsys):
    a, b = tmp_path / "a", tmp_path / "b"
    assert main(["scenes", "generate", "--count", "2", "--seed", "3", "--out", str(a)]) == EXIT_OK
    assert main(["scenes", "generate", "--count", "2", "--seed", "3", "--out", str(b)]) == EXIT_OK
    files = sorted(p.name for p in a.glob("*.yaml"))
    assert len(files) == 2 and files == sorted(p.name for p in b.glob("*.yaml"))
    hidden = {".wmm-scenes.json", ".wmm-scenes.lock"}  # the manifest and the lock (wmm.atomic)
    assert {p.name for p in a.iterdir()} == {*files, *hidden}
    assert all((a / f).read_bytes() == (b / f).read_bytes() for f in files)
    assert main(["validate", *(str(a / f) for f in files)]) == EXIT_OK
    assert main(["scenes", "generate", "--count", "0", "--seed", "3", "--out", str(a)]) == 2
    assert "--count must be between 1 and 10000" in capsys.readouterr().err


def test_stale_bytecode_is_found(tmp_path):
    """The end-to-end row says when each start compiles modules: a module never compiled, and
    one edited after it was (another size), are stale; a compiled one is not."""
    import os
    import py_compile

    from wmm.bench.end_to_end import stale_bytecode

    pkg = tmp_path / "pkg"
    pkg.mkdir()
    for name in ("fresh", "edited", "never"):
        (pkg / f"{name}.py").write_text("x = 1\n")
    for name in ("fresh", "edited"):
        py_compile.compile(str(pkg / f"{name}.py"), doraise=True)
    (pkg / "edited.py").write_text("x = 12\n")
    st = (pkg / "fresh.py").stat()
    os.utime(pkg / "edited.py", ns=(st.st_atime_ns, st.st_mtime_ns))  # the same mtime
    assert stale_bytecode(pkg) == ["pkg/edited.py", "pkg/never.py"]


@pytest.mark.skipif(not hasattr(__import__("os"), "sched_getaffinity"), reason="Linux only")
def test_the_end_to_end_section_binds_itself_to_one_core_and_back():
    import os
    import threading

    from wmm.bench.end_to_end import _threads, on_one_core

    go = threading.Event()
    other = threading.Thread(target=go.wait, daemon=True)  # a thread started before
    other.start()
    tid = other.native_id
    before = os.sched_getaffinity(0)
    try:
        with on_one_core() as core:
            assert os.sched_getaffinity(0) == {core} == {min(before)}
            assert tid in _threads() and os.sched_getaffinity(tid) == {core}
            # a process it starts inherits the binding
            out = subprocess.run(
                [sys.executable, "-c", "import os; print(sorted(os.sched_getaffinity(0)))"],
                capture_output=True,
                text=True,
                check=True,
            ).stdout
            assert out.strip() == f"[{core}]"
        assert os.sched_getaffinity(0) == before == os.sched_getaffinity(tid)
    finally:
        go.set()
        other.join()
