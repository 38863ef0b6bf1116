"""Output paths (issue 11): wmm writes only what it owns, never a device, a FIFO, a link or the
scenario; a full disk or a folder that cannot be renamed loses no results; a killed run's
litter is cleaned by the next run."""

from __future__ import annotations

import errno
import json
import os
import stat
from pathlib import Path

import pytest
from helpers import REPO, free_scenario_text

import wmm.atomic as atomic
from wmm.atomic import MANIFEST, atomic_output_dir, atomic_write_text, read_manifest
from wmm.cli import EXIT_BAD_INPUT, EXIT_FAILED, EXIT_WRITE, main

FREE = "outputs:\n  plots: false\n"


@pytest.fixture
def scenario(tmp_path) -> Path:
    path = tmp_path / "free.yaml"
    path.write_text(free_scenario_text(extra=FREE))
    return path


def run(scenario, out, *extra) -> int:
    return main(["run", str(scenario), "--out", str(out), "--quiet", "--duration", "0.2", *extra])


def snapshot(folder: Path) -> dict:
    return {
        p.relative_to(folder).as_posix(): p.read_bytes() if p.is_file() else None
        for p in sorted(folder.rglob("*"))
    }


# ------------------------------------------------------------------ --html
def test_html_refuses_a_fifo_and_a_device(scenario, tmp_path, capsys):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    assert run(scenario, tmp_path / "r", "--html", str(fifo)) == EXIT_BAD_INPUT
    assert "is a FIFO" in capsys.readouterr().err
    assert stat.S_ISFIFO(os.stat(fifo).st_mode) and not (tmp_path / "r").exists()
    null_before = os.stat("/dev/null")
    assert run(scenario, tmp_path / "r", "--html", "/dev/null") == EXIT_BAD_INPUT
    assert "is a character device" in capsys.readouterr().err
    assert stat.S_ISCHR(os.stat("/dev/null").st_mode)
    assert os.stat("/dev/null").st_ino == null_before.st_ino


def test_html_never_overwrites_the_scenario(scenario, tmp_path, capsys):
    before = scenario.read_bytes()
    assert run(scenario, tmp_path / "r", "--html", str(scenario)) == EXIT_BAD_INPUT
    assert "is an input of this run" in capsys.readouterr().err
    link = tmp_path / "link.html"
    link.symlink_to(scenario)  # the same file through a link
    assert run(scenario, tmp_path / "r", "--html", str(link)) == EXIT_BAD_INPUT
    assert scenario.read_bytes() == before and link.is_symlink()


def test_html_through_a_symlink_writes_its_target_and_keeps_the_link(scenario, tmp_path):
    target = tmp_path / "pages" / "view.html"
    target.parent.mkdir()
    target.write_text("old")
    link = tmp_path / "view.html"
    link.symlink_to(target)
    assert run(scenario, tmp_path / "r", "--html", str(link)) == EXIT_FAILED  # too short to arrive
    assert link.is_symlink() and "MeshCat" in target.read_text()


def test_view_html_to_a_device_is_refused_and_view_html_joins_the_manifest(
    scenario, tmp_path, capsys
):
    out = tmp_path / "r"
    run(scenario, out)
    assert main(["view", str(out), "--html", "/dev/null"]) == EXIT_BAD_INPUT
    assert "is a character device" in capsys.readouterr().err
    assert main(["view", str(out), "--html", str(out / "summary.json")]) == EXIT_BAD_INPUT
    assert main(["view", str(out)]) == 0
    assert "view.html" in read_manifest(out)
    assert run(scenario, out) == EXIT_FAILED  # the folder, view.html included, is wmm's


# ------------------------------------------------------------------- --out
def test_out_with_files_wmm_did_not_write_is_left_untouched(scenario, tmp_path, capsys):
    p = tmp_path / "p"
    (p / "src").mkdir(parents=True)
    (p / "summary.json").write_text("{}")
    (p / "scenario.json").write_text("{}")
    (p / "src" / "main.c").write_text("x")
    before = snapshot(p)
    assert run(scenario, p) == EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert "holds files wmm did not write there" in err and "src" in err
    assert snapshot(p) == before


def test_a_file_added_to_a_results_folder_protects_it(scenario, tmp_path, capsys):
    out = tmp_path / "r"
    run(scenario, out)
    (out / "notes.txt").write_text("mine")
    assert run(scenario, out) == EXIT_BAD_INPUT
    assert "notes.txt" in capsys.readouterr().err
    assert (out / "notes.txt").read_text() == "mine"


def test_results_are_replaced_whole_and_listed_in_the_manifest(scenario, tmp_path):
    out = tmp_path / "r"
    run(scenario, out)
    files = read_manifest(out)
    assert set(files) == {p.name for p in out.iterdir()} - {MANIFEST}
    assert {"summary.json", "scenario.json", "trajectory.csv", "scenario.yaml"} <= set(files)
    assert run(scenario, out) == EXIT_FAILED
    assert sorted(p.name for p in tmp_path.iterdir()) == ["free.yaml", "r"]  # no litter


def test_a_folder_that_cannot_be_renamed_is_written_in_place(scenario, tmp_path, monkeypatch):
    """A mount point (EBUSY on rename): the results go into it, and nothing is lost."""
    out = tmp_path / "mnt"
    out.mkdir()
    real_replace = os.replace

    def no_rename_of_out(src, dst, **dir_fds):  # a file's write passes its folder's fd
        if Path(src) == out:
            raise OSError(errno.EBUSY, "Device or resource busy", str(src))
        return real_replace(src, dst, **dir_fds)

    monkeypatch.setattr(os, "replace", no_rename_of_out)
    assert run(scenario, out) == EXIT_FAILED
    assert (out / "summary.json").is_file() and read_manifest(out)
    first = json.loads((out / "summary.json").read_text())
    assert run(scenario, out) == EXIT_FAILED  # again, into the same mount point
    assert json.loads((out / "summary.json").read_text())["sim_time_s"] == first["sim_time_s"]
    assert sorted(p.name for p in out.iterdir()) == sorted([*read_manifest(out), MANIFEST])
    assert sorted(p.name for p in tmp_path.iterdir()) == ["free.yaml", "mnt"]


def test_a_mount_point_is_detected_before_the_write(scenario, tmp_path, monkeypatch):
    out = tmp_path / "mnt"
    out.mkdir()
    monkeypatch.setattr(atomic.os.path, "ismount", lambda p: Path(p) == out)
    assert run(scenario, out) == EXIT_FAILED
    assert out.is_dir() and (out / "trajectory.csv").is_file()


def test_out_dot_inside_a_results_folder(scenario, tmp_path, monkeypatch):
    out = tmp_path / "r"
    run(scenario, out)
    monkeypatch.chdir(out)
    assert main(["run", str(scenario), "--out", ".", "--quiet", "--duration", "0.2"]) == EXIT_FAILED
    assert Path.cwd() == out and (out / "summary.json").is_file() and read_manifest(out)


def test_an_interrupted_in_place_write_is_incomplete_then_cleaned(scenario, tmp_path, capsys):
    out = tmp_path / "r"
    run(scenario, out)
    # As a kill in the middle of an in-place update leaves it: the pending list, no manifest.
    (out / ".wmm-results.pending.json").write_text(json.dumps({"files": read_manifest(out)}))
    (out / MANIFEST).unlink()
    assert main(["view", str(out)]) == EXIT_BAD_INPUT
    assert "incomplete" in capsys.readouterr().err
    assert run(scenario, out) == EXIT_FAILED  # the next run owns and replaces it
    assert read_manifest(out) and not (out / ".wmm-results.pending.json").exists()


# ------------------------------------------------------------ environment
def test_a_full_disk_is_exit_5_and_keeps_the_old_results(scenario, tmp_path, monkeypatch, capsys):
    out = tmp_path / "r"
    run(scenario, out)
    before = snapshot(out)
    import wmm.results.writer as writer

    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(writer, "write_trajectory_csv", full)
    import wmm.results.save as save

    monkeypatch.setattr(save, "write_trajectory_csv", full)
    assert run(scenario, out) == EXIT_WRITE
    err = capsys.readouterr().err
    assert f"cannot write the results into {out}: no space left on the device" in err
    assert snapshot(out) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["free.yaml", "r"]


def test_the_verdict_comes_before_the_files_and_where_they_are_after(
    scenario, tmp_path, monkeypatch, capsys
):
    """``wmm run`` prints its verdict when the run is over, before it writes the files and
    draws the figures (a third of the paper's run on one core, issue 13), and where the
    results are once they are there; a write that fails after a good run still shows the
    verdict, then the error (exit 5)."""
    import wmm.results as results

    seen = {}
    save = results.save_outcome

    def watched(outcome, out_dir, **kwargs):
        seen["before"] = capsys.readouterr().out
        save(outcome, out_dir, **kwargs)

    monkeypatch.setattr(results, "save_outcome", watched)
    out = tmp_path / "r"
    assert run(scenario, out) == EXIT_FAILED  # 0.2 s: the goal is not reached
    after = capsys.readouterr().out
    assert seen["before"].startswith("FAILED: ") and "simulated in" in seen["before"]
    assert "results in" not in seen["before"]
    assert after == f"  results in {out}\n" and (out / "summary.json").is_file()

    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(results, "save_outcome", save)
    import wmm.results.save as save_module

    monkeypatch.setattr(save_module, "write_trajectory_csv", full)
    assert run(scenario, tmp_path / "s") == EXIT_WRITE
    printed = capsys.readouterr()
    assert printed.out.startswith("FAILED: ") and "results in" not in printed.out
    assert "no space left on the device" in printed.err and not (tmp_path / "s").exists()


@pytest.mark.skipif(not Path("/dev/full").exists(), reason="no /dev/full here")
@pytest.mark.parametrize("unbuffered", ["", "1"])
def test_a_stdout_that_takes_nothing_costs_no_results(tmp_path, unbuffered):
    """stdout on /dev/full (every write fails: at the verdict's flush, or in its write
    itself where Python's streams are unbuffered): the results are written all the same and
    the successful run ends with 120, Python's own code for output it could not flush."""
    import subprocess
    import sys

    from wmm.cli import EXIT_OUTPUT

    scenario = tmp_path / "free.yaml"
    scenario.write_text(free_scenario_text(extra="outputs: {plots: false}\n"))
    out = tmp_path / "r"
    env = {k: v for k, v in os.environ.items() if k != "PYTHONUNBUFFERED"}
    if unbuffered:
        env["PYTHONUNBUFFERED"] = unbuffered
    with open("/dev/full", "w") as full:
        proc = subprocess.run(
            [sys.executable, "-m", "wmm", "run", str(scenario), "--out", str(out), "--quiet"],
            stdout=full,
            stderr=subprocess.PIPE,
            text=True,
            env=env,
            timeout=300,
        )
    assert proc.returncode == EXIT_OUTPUT, proc.stderr
    assert json.loads((out / "summary.json").read_text())["success"] is True
    assert (out / "trajectory.csv").is_file() and proc.stderr == ""


def test_litter_of_a_killed_run_is_removed_by_the_next(scenario, tmp_path):
    dead = 2**22 + 12345  # above the kernel's pid_max default: no such process
    for name in (f".r.tmp-{dead}-abc", f".r.old-{dead}-def"):
        (tmp_path / name / "x").mkdir(parents=True)
    alive = tmp_path / f".r.tmp-{os.getpid()}-mine"  # a live process's folder is kept
    alive.mkdir()
    run(scenario, tmp_path / "r")
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["free.yaml", "r", alive.name])


def test_stale_meshcat_logs_are_removed(tmp_path, monkeypatch):
    from wmm.viz import server

    monkeypatch.setattr(server.tempfile, "gettempdir", lambda: str(tmp_path))
    dead = 2**22 + 12345
    stale = tmp_path / f"wmm-meshcat-{dead}-x.log"
    mine = tmp_path / f"wmm-meshcat-{os.getpid()}-y.log"
    other = tmp_path / "unrelated.log"
    for p in (stale, mine, other):
        p.write_text("log")
    server._remove_stale_logs()
    assert not stale.exists() and mine.exists() and other.exists()


def test_atomic_write_text_never_writes_through_a_symlink(tmp_path):
    """A link at the destination is refused: neither it nor its target changes (a file the
    user names through a link is resolved first, by check_output_file)."""
    target = tmp_path / "t.txt"
    target.write_text("a")
    link = tmp_path / "l.txt"
    link.symlink_to(target)
    with pytest.raises(atomic.OutputError, match="l.txt: it is a symbolic link"):
        atomic_write_text(link, "b")
    assert link.is_symlink() and os.readlink(link) == str(target) and target.read_text() == "a"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["l.txt", "t.txt"]  # no temporary


def test_atomic_output_dir_removes_its_staging_on_error(tmp_path):
    out = tmp_path / "r"
    with pytest.raises(RuntimeError), atomic_output_dir(out) as staging:
        (staging / "a.txt").write_text("x")
        raise RuntimeError("boom")
    assert list(tmp_path.iterdir()) == []


def test_an_unreadable_robot_mesh_is_the_urdfs_fault_not_collision_excludes(tmp_path, capsys):
    """A collision mesh that cannot be read is reported at robot.urdf (issue 11, item 12)."""
    urdf = (REPO / "urdf" / "wmm.urdf").read_text()
    start = urdf.index("<collision>", urdf.index('<link name="link_3">'))
    end = urdf.index("</collision>", start)
    broken = (
        urdf[:start]
        + '<collision><geometry><mesh filename="no_such_mesh.stl"/></geometry>'
        + urdf[end:]
    )
    (tmp_path / "broken.urdf").write_text(broken)
    path = tmp_path / "s.yaml"
    path.write_text(free_scenario_text(tmp_path / "broken.urdf", FREE))
    assert main(["validate", str(path)]) == EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert ": robot.urdf:" in err and "collision_exclude" not in err, err
