"""The output rule of every command that writes (wmm.atomic): a folder is wmm's only when its
manifest says so (or it is new or empty); anything else in it is refused, exit 2; no write
follows a symbolic link; temporary files have unpredictable names and go on every way out;
a file wmm did not write is never replaced; one sweep at a time writes into a folder.

Each class is tested on the command users type (`wmm sweep`, `wmm sweep --report`,
`wmm view`, `wmm scenes generate`, `wmm run`), with the sweep's runs replaced by an
in-process stand-in where the runs themselves do not matter (the folder rule does not
depend on them), and property-based over folder contents: links planted at every name
wmm writes, files of the user's, tampered manifests."""

from __future__ import annotations

import contextlib
import io
import json
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest
from helpers import REPO, free_scenario_text
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

import wmm.sweep
import wmm.sweep.execute as execute
import wmm.sweep.report as report
from wmm.atomic import MANIFEST, OwnedFolder, read_manifest
from wmm.cli import EXIT_BAD_INPUT, EXIT_OK, main
from wmm.errors import OutputError
from wmm.sweep import TaskResult, load_sweep, read_runs, sweep_folder

ALLOWED = {0, 1, 2, 130}
TESTS = Path(__file__).resolve().parent
SWEEP = """name: tiny
scenarios:
  - free.yaml
methods:
  paper: {}
  qp: {method: reactive_qp}
seeds: [0, 1]
overrides: {simulation: {duration: 0.2}}
"""
SWEEP_FILES = ("sweep.json", "runs.csv", "report.md", *report.REPORT_FILES[2:])


# ------------------------------------------------------------------ helpers
def snapshot(root: Path) -> dict:
    """Every entry below ``root`` by its lstat: a link's target, a file's bytes, a folder."""
    out = {}
    if not os.path.lexists(root):
        return out
    for dirpath, dirnames, filenames in os.walk(root):
        for name in dirnames + filenames:
            p = Path(dirpath) / name
            rel = p.relative_to(root).as_posix()
            if p.is_symlink():
                out[rel] = ("link", os.readlink(p))
            elif p.is_dir():
                out[rel] = ("dir",)
            else:
                out[rel] = ("file", p.read_bytes())
    return out


@pytest.fixture(scope="module")
def spec_dir(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("spec")
    (d / "free.yaml").write_text(free_scenario_text(extra="outputs: {plots: false}\n"))
    (d / "sweep.yaml").write_text(SWEEP)
    return d


@pytest.fixture(scope="module")
def spec(spec_dir):
    return load_sweep(spec_dir / "sweep.yaml")


class FakeRuns:
    """``run_tasks`` in this process: each task 'refused' at once, its key remembered."""

    def __init__(self) -> None:
        self.keys: list[str] = []

    def __call__(self, function, tasks, on_done, *, workers=None, cluster=None, on_ready=None):
        if not tasks:
            return
        if on_ready is not None:
            on_ready()
        for t in tasks:
            self.keys.append(t.key)
            value = {"refused": "not run (a test's stand-in)", "measures": {}, "log": []}
            on_done(TaskResult(t.key, True, value, None, (), "test", 0.0))


@pytest.fixture
def fake(monkeypatch, spec):
    """Sweeps without runs or plots: the folder's writes are all there is to test."""
    runs = FakeRuns()
    monkeypatch.setattr(execute, "run_tasks", runs)
    monkeypatch.setattr(wmm.sweep, "load_sweep", lambda *a, **k: spec)
    names = report.REPORT_FILES[2:]
    monkeypatch.setattr(report, "_plots", lambda recs, methods: {n: b"png" for n in names})
    return runs


def sweep(spec_dir, out, *extra) -> int:
    return main(["sweep", str(spec_dir / "sweep.yaml"), "--out", str(out), "--quiet", *extra])


def made_sweep(spec_dir, tmp_path) -> Path:
    out = tmp_path / "out"
    assert sweep(spec_dir, out) == EXIT_OK
    return out


# --------------------------------------------------------- sweep: ownership
def test_a_users_folder_is_refused_and_left_as_it_was(fake, spec_dir, tmp_path, capsys):
    """The user's own report.md and runs.csv are not replaced: the folder is refused."""
    out = tmp_path / "mine"
    out.mkdir()
    (out / "report.md").write_text("my report")
    (out / "runs.csv").write_text("my,table\n")
    before = snapshot(out)
    assert sweep(spec_dir, out) == EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert "holds what wmm did not write there" in err and "report.md" in err and "runs.csv" in err
    assert snapshot(out) == before and fake.keys == []
    assert main(["sweep", "--report", str(out)]) == EXIT_BAD_INPUT
    assert snapshot(out) == before


def test_a_sweep_folder_has_a_manifest_and_resumes_running_nothing_twice(fake, spec_dir, tmp_path):
    out = made_sweep(spec_dir, tmp_path)
    assert len(fake.keys) == 4 == len(set(fake.keys))
    manifest = json.loads((out / ".wmm-sweep.json").read_text())
    assert manifest["written_by"] == "wmm" and manifest["kind"] == "sweep"
    assert set(manifest["files"]) == {*SWEEP_FILES, "runs"}
    before = snapshot(out / "runs")
    assert sweep(spec_dir, out) == EXIT_OK  # the same sweep again: every run skipped
    assert len(fake.keys) == 4 and snapshot(out / "runs") == before
    assert main(["sweep", "--report", str(out)]) == EXIT_OK
    assert not [p for p in out.rglob("*.tmp")]
    # A file of the user's added to the folder protects it, as in a results folder.
    (out / "notes.md").write_text("mine")
    assert sweep(spec_dir, out) == EXIT_BAD_INPUT
    assert main(["sweep", "--report", str(out)]) == EXIT_BAD_INPUT
    assert (out / "notes.md").read_text() == "mine"


def test_a_stranger_in_runs_is_refused(fake, spec_dir, tmp_path, capsys):
    out = made_sweep(spec_dir, tmp_path)
    (out / "runs" / "README").write_text("mine")
    before = snapshot(out)
    assert sweep(spec_dir, out) == EXIT_BAD_INPUT
    assert "runs/README" in capsys.readouterr().err
    assert snapshot(out) == before


def test_a_run_wmm_records_again_replaces_only_its_own_record(fake, spec_dir, tmp_path):
    """A damaged record is run again and replaced: the file is wmm's (runs/ is)."""
    out = made_sweep(spec_dir, tmp_path)
    victim = sorted((out / "runs").iterdir())[0]
    victim.write_text("{cut off")
    assert sweep(spec_dir, out) == EXIT_OK
    assert fake.keys[4:] == [victim.stem]
    assert json.loads(victim.read_text())["key"] == victim.stem


# ------------------------------------------------------------ sweep: links
@pytest.mark.parametrize(
    "name",
    ["report.md", "runs.csv", "sweep.json", "cdf_time_to_goal_s.png", ".wmm-sweep.json",
     ".wmm-sweep.lock", "runs", "runs/KEY"],
)  # fmt: skip
@pytest.mark.parametrize("command", ["sweep", "report"])
def test_a_link_planted_in_a_sweep_folder_is_refused(fake, spec_dir, tmp_path, name, command):
    out = made_sweep(spec_dir, tmp_path)
    outside = tmp_path / "outside"
    outside.mkdir()
    (outside / "precious.txt").write_text("mine")
    if name == "runs/KEY":
        name = f"runs/{sorted((out / 'runs').iterdir())[0].name}"
    dest = out / name
    target = outside if name == "runs" else outside / "precious.txt"
    if dest.is_dir():
        for p in dest.iterdir():
            p.replace(outside / p.name)  # the records go outside: runs/ itself a link to them
        dest.rmdir()
    else:
        dest.unlink()
    dest.symlink_to(target)
    before_out, before_outside = snapshot(out), snapshot(outside)
    code = sweep(spec_dir, out) if command == "sweep" else main(["sweep", "--report", str(out)])
    assert code == EXIT_BAD_INPUT
    assert snapshot(out) == before_out and snapshot(outside) == before_outside


def test_the_sweep_folder_itself_a_link_is_refused(fake, spec_dir, tmp_path, capsys):
    real = made_sweep(spec_dir, tmp_path)
    link = tmp_path / "link"
    link.symlink_to(real)
    before = snapshot(real)
    assert sweep(spec_dir, link) == EXIT_BAD_INPUT
    assert "is a symbolic link" in capsys.readouterr().err
    assert main(["sweep", "--report", str(link)]) == EXIT_BAD_INPUT
    assert snapshot(real) == before and fake.keys[4:] == []


# ------------------------------------------------------------- sweep: lock
def test_a_second_sweep_into_a_locked_folder_is_refused_at_once(
    fake, spec_dir, spec, tmp_path, capsys
):
    """While a sweep holds the folder (here: this process, as a sweep holds it), another is
    refused with exit 2 naming it, runs nothing, and writes nothing; once it ends, the same
    command completes the sweep."""
    out = tmp_path / "out"
    holder = sweep_folder(out).open()
    try:
        before = snapshot(out)
        assert sweep(spec_dir, out) == EXIT_BAD_INPUT
        err = capsys.readouterr().err
        assert f"another wmm sweep (pid {os.getpid()}) is writing into it" in err, err
        assert main(["sweep", "--report", str(out)]) == EXIT_BAD_INPUT
        assert snapshot(out) == before and fake.keys == []
    finally:
        holder.close()
    assert sweep(spec_dir, out) == EXIT_OK
    assert sorted(fake.keys) == sorted(r.key for r in spec.runs)


def test_two_sweeps_into_one_folder_run_each_key_once(spec_dir, tmp_path, fake, capsys):
    """A real sweep in another process, its one worker held at its first run by a gate the
    test opens; a second sweep started meanwhile is refused (exit 2, naming the first's
    pid); the first then finishes every run, each once; a third skips them all."""
    gate = tmp_path / "gate"
    gate.mkdir()
    out = tmp_path / "out"
    boot = (
        "import sys; sys.path.insert(0, sys.argv.pop(1)); "
        "import wmm.sweep.execute as e; e.RUN_FUNCTION = 'sweep_tasks:gated_run'; "
        "from wmm.cli import main; sys.exit(main(sys.argv[1:]))"
    )
    env = {**os.environ, "WMM_TEST_GATE": str(gate), "PYTHONPATH": str(REPO)}
    args = ["sweep", str(spec_dir / "sweep.yaml"), "--out", str(out), "--workers", "1", "--quiet"]
    first = subprocess.Popen(
        [sys.executable, "-c", boot, str(TESTS), *args],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        for _ in range(6000):  # its first run has started: the folder is locked
            if (gate / "started").exists() or first.poll() is not None:
                break
            with contextlib.suppress(subprocess.TimeoutExpired):
                first.wait(timeout=0.05)
        assert (gate / "started").exists(), first.communicate()
        assert sweep(spec_dir, out) == EXIT_BAD_INPUT
        err = capsys.readouterr().err
        assert f"another wmm sweep (pid {first.pid}) is writing into it" in err, err
        assert fake.keys == []
        (gate / "open").write_text("")
        _, stderr = first.communicate(timeout=600)
    finally:
        (gate / "open").write_text("")
        if first.poll() is None:
            first.kill()
            first.communicate()
    assert first.returncode == EXIT_OK, stderr
    made = (gate / "runs.log").read_text().splitlines()
    assert len(made) == 4 == len(set(made))  # each run once
    assert len(read_runs(out)) == 4
    assert sweep(spec_dir, out) == EXIT_OK and fake.keys == []  # nothing left to run


# ------------------------------------------------------ sweep: --cluster
def test_a_refused_cluster_leaves_no_folder(fake, spec_dir, tmp_path, monkeypatch, capsys):
    """The folder is made once the runs can start: a scheduler that cannot be reached
    leaves nothing behind (the real connect, its client refused)."""
    distributed = pytest.importorskip("distributed")
    from wmm.sweep import pool

    def no_scheduler(address, **kwargs):
        raise OSError(f"Timed out trying to connect to {address}")

    monkeypatch.setattr(distributed, "Client", no_scheduler)
    monkeypatch.setattr(execute, "run_tasks", pool.run_tasks)
    out = tmp_path / "out"
    code = sweep(spec_dir, out, "--cluster", "tcp://127.0.0.1:9")
    assert code == EXIT_BAD_INPUT and "cannot connect" in capsys.readouterr().err
    assert not os.path.lexists(out) and sorted(p.name for p in tmp_path.iterdir()) == []


def test_a_folder_that_appears_while_the_sweep_starts_is_refused(tmp_path, spec, monkeypatch):
    """Between the check and the first run another sweep made the folder: it may have run
    any run, so this one stops (exit 2) rather than run one twice."""
    out = tmp_path / "out"

    def meanwhile(function, tasks, on_done, *, workers=None, cluster=None, on_ready=None):
        other = sweep_folder(out).open()
        other.close()
        on_ready()

    monkeypatch.setattr(execute, "run_tasks", meanwhile)
    with pytest.raises(OutputError, match="appeared while this wmm sweep"):
        execute.run_sweep(spec, out)
    assert read_runs(out) == {}


# ------------------------------------------------- sweep: property-based
KINDS = ("absent", "file", "link-file", "link-dir", "dir")
DESTS = (*SWEEP_FILES, ".wmm-sweep.lock", "notes.txt")
MANIFESTS = ("absent", "valid", "garbage", "not-wmm", "link")


@st.composite
def folder_states(draw):
    """Mostly a sweep's own folder with one to three things planted at the names wmm
    writes (a link above all), else a new, empty or linked folder; the manifest kept,
    rewritten to list any names, or tampered."""
    link = st.sampled_from(("link-file", "link-dir"))
    return {
        "self": draw(st.sampled_from(("sweep", "sweep", "sweep", "dir", "new", "link"))),
        "entries": draw(
            st.dictionaries(
                st.sampled_from(DESTS), st.one_of(link, st.sampled_from(KINDS)), max_size=3
            )
        ),
        "runs": draw(
            st.sampled_from(("keep", "keep", "keep", "absent", "dir", "file", "link-dir"))
        ),
        "records": {
            i: draw(
                st.sampled_from(("keep", "keep", "absent", "valid", "garbage", "link-file", "dir"))
            )
            for i in range(2)
        },
        "manifest": draw(st.sampled_from(("keep", "keep", "keep", "valid", *MANIFESTS))),
        "listed": draw(st.sets(st.sampled_from(DESTS)))
        | ({"runs"} if draw(st.integers(0, 3)) else set()),
    }


def _plant(root: Path, outside: Path, state: dict, spec, spec_dir) -> Path:
    """The folder ``state`` describes: new, a link, empty, or a sweep's (made by a sweep),
    then files, links and folders planted at wmm's names, and the manifest tampered."""
    out = root / "out"
    if state["self"] == "new":
        return out
    if state["self"] == "link":
        (outside / "folder").mkdir(exist_ok=True)
        out.symlink_to(outside / "folder")
        return out
    if state["self"] == "sweep":
        assert sweep(spec_dir, out) == EXIT_OK
    else:
        out.mkdir()

    def put(path: Path, kind: str, content: bytes) -> None:
        if kind == "keep":
            return
        if path.is_dir() and not path.is_symlink():
            shutil.rmtree(path)
        elif os.path.lexists(path):
            path.unlink()
        if kind == "file":
            path.write_bytes(content)
        elif kind == "link-file":
            path.symlink_to(outside / "victim.txt")
        elif kind == "link-dir":
            path.symlink_to(outside / "victim_dir")
        elif kind == "dir":
            path.mkdir()

    for name, kind in state["entries"].items():
        put(out / name, kind, b"the user's own " + name.encode())
    if state["runs"] != "keep" or not (out / "runs").is_dir():
        put(out / "runs", "dir" if state["runs"] == "keep" else state["runs"], b"runs")
    if (out / "runs").is_dir() and not (out / "runs").is_symlink():
        keys = sorted(r.key for r in spec.runs)
        for i, kind in state["records"].items():
            rec = out / "runs" / f"{keys[i]}.json"
            if kind == "valid":
                put(rec, "absent", b"")
                rec.write_text(json.dumps({**VALID_RECORD, "key": keys[i]}))
            else:
                put(rec, kind, b"{not json")
    m = out / ".wmm-sweep.json"
    kind = state["manifest"]
    if kind == "keep" and state["self"] == "sweep":
        return out
    put(m, "absent", b"")
    if kind == "valid" or kind == "keep":
        files = sorted(state["listed"])
        m.write_text(json.dumps({"written_by": "wmm", "kind": "sweep", "files": files}))
    elif kind == "garbage":
        m.write_text("{]")
    elif kind == "not-wmm":
        m.write_text(json.dumps({"written_by": "someone", "kind": "sweep", "files": []}))
    elif kind == "link":
        m.symlink_to(outside / "victim.txt")
    return out


VALID_RECORD = {
    "scenario": "free", "source": "free.yaml", "method": "paper", "seed": 0, "grid": {},
    "status": "refused", "reason": "planted", "success": False, "failures": [],
    "worker": "test", "measures": {}, "summary": None,
}  # fmt: skip


def _links_and_strangers(before: dict) -> dict:
    """What must be as it was: every link, and every file the manifest does not list."""
    listed = {"runs", ".wmm-sweep.json", ".wmm-sweep.lock"}  # wmm's names
    entry = before.get(".wmm-sweep.json")
    if entry is not None and entry[0] == "file":
        with contextlib.suppress(ValueError):
            data = json.loads(entry[1])
            if isinstance(data, dict) and data.get("written_by") == "wmm":
                listed |= {f for f in data.get("files") or () if isinstance(f, str)}
    keep = {}
    for rel, entry in before.items():
        if entry[0] == "link" or rel.split("/", 1)[0] not in listed:
            keep[rel] = entry
    return keep


@settings(
    max_examples=80,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(state=folder_states())
@pytest.mark.parametrize("command", ["sweep", "report"])
def test_any_folder_content_leaves_every_file_outside_as_it_was(
    fake, spec_dir, spec, command, state
):
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        outside = root / "outside"
        outside.mkdir()
        (outside / "victim.txt").write_text("precious")
        (outside / "victim_dir").mkdir()
        (outside / "victim_dir" / "x").write_text("precious too")
        with contextlib.redirect_stderr(io.StringIO()), contextlib.redirect_stdout(io.StringIO()):
            out = _plant(root, outside, state, spec, spec_dir)
            before_outside, before = snapshot(outside), snapshot(out)
            had = set(read_runs(out)) if os.path.isdir(out) else set()
            fake.keys.clear()
            if command == "sweep":
                code = sweep(spec_dir, out)
            else:
                code = main(["sweep", "--report", str(out)])
        event(f"exit {code}")
        assert code in ALLOWED
        assert snapshot(outside) == before_outside  # links and their targets included
        after = snapshot(out)
        for rel, entry in _links_and_strangers(before).items():
            assert after.get(rel) == entry, rel
        assert len(fake.keys) == len(set(fake.keys)) and not had & set(fake.keys)  # none twice
        links = any(e[0] == "link" for e in before.values()) or state["self"] == "link"
        if links:
            assert code == EXIT_BAD_INPUT and after == before
        if code == EXIT_OK:
            assert read_manifest(out) is None  # a sweep folder is not a run's results
            assert sweep_folder(out).check() is None
            if command == "sweep":
                assert len(read_runs(out)) == 4


# ------------------------------------------------------------------- view
@pytest.fixture(scope="module")
def results(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("results")
    scenario = d / "free.yaml"
    scenario.write_text(free_scenario_text(extra="outputs: {plots: false}\n"))
    out = d / "r"
    main(["run", str(scenario), "--out", str(out), "--quiet", "--duration", "0.2"])
    assert read_manifest(out)
    return out


def _copy(results: Path, tmp_path: Path) -> Path:
    out = tmp_path / "r"
    shutil.copytree(results, out)
    return out


@pytest.mark.parametrize("name", ["view.html", MANIFEST])
def test_view_writes_nothing_through_a_planted_link(results, tmp_path, name, capsys):
    out = _copy(results, tmp_path)
    victim = tmp_path / "victim.txt"
    victim.write_text("precious")
    (out / name).unlink(missing_ok=True)
    (out / name).symlink_to(victim)
    code = main(["view", str(out)])
    assert victim.read_text() == "precious" and (out / name).is_symlink()
    if name == "view.html":
        assert code == EXIT_BAD_INPUT and "symbolic link" in capsys.readouterr().err
    else:  # a link is no manifest: the page is written, and listed nowhere
        assert code == EXIT_OK and "MeshCat" in (out / "view.html").read_text()


def test_view_never_replaces_a_page_wmm_did_not_write(results, tmp_path, capsys):
    out = _copy(results, tmp_path)
    (out / "view.html").write_text("my page")
    assert main(["view", str(out)]) == EXIT_BAD_INPUT
    assert "a file wmm did not write" in capsys.readouterr().err
    assert (out / "view.html").read_text() == "my page"
    (out / "view.html").unlink()
    assert main(["view", str(out)]) == EXIT_OK and "view.html" in read_manifest(out)
    assert main(["view", str(out)]) == EXIT_OK  # its own page, replaced


def test_view_of_a_linked_folder_is_refused(results, tmp_path):
    out = _copy(results, tmp_path)
    link = tmp_path / "link"
    link.symlink_to(out)
    before = snapshot(out)
    assert main(["view", str(link)]) == EXIT_BAD_INPUT
    assert snapshot(out) == before


# --------------------------------------------------------------------- run
def test_run_refuses_a_linked_out_and_a_listed_link(results, tmp_path, capsys):
    scenario = results.parent / "free.yaml"
    real = _copy(results, tmp_path)
    link = tmp_path / "link"
    link.symlink_to(real)
    before = snapshot(real)
    args = ["--quiet", "--duration", "0.2"]
    assert main(["run", str(scenario), "--out", str(link), *args]) == EXIT_BAD_INPUT
    assert "is a symbolic link" in capsys.readouterr().err and snapshot(real) == before
    victim = tmp_path / "victim.txt"
    victim.write_text("precious")
    (real / "summary.json").unlink()
    (real / "summary.json").symlink_to(victim)  # listed in the manifest, but a link
    assert main(["run", str(scenario), "--out", str(real), *args]) == EXIT_BAD_INPUT
    assert victim.read_text() == "precious" and (real / "summary.json").is_symlink()


# ------------------------------------------------------------------ scenes
@pytest.fixture
def quick_scenes(monkeypatch):
    """Scenes without the generator (1.5 s a scene): the writes are what is tested."""
    import wmm.scenes.writer as writer

    def generate(count, seed, robot="paper", params=None):
        return [
            {"name": f"scene_{robot}_{seed}_{i:03d}", "robot": {"urdf": "x.urdf"}, "seed": seed}
            for i in range(count)
        ]

    monkeypatch.setattr(writer, "generate", generate)


def scenes(out, seed=1) -> int:
    return main(["scenes", "generate", "--count", "2", "--seed", str(seed), "--out", str(out)])


def test_scenes_never_replace_the_users_files_nor_follow_links(quick_scenes, tmp_path, capsys):
    out = tmp_path / "s"
    out.mkdir()
    mine = out / "scene_paper_1_000.yaml"
    mine.write_text("my scene")
    assert scenes(out) == EXIT_BAD_INPUT
    assert "scene_paper_1_000.yaml" in capsys.readouterr().err
    assert mine.read_text() == "my scene" and sorted(os.listdir(out)) == [mine.name]
    mine.unlink()
    victim = tmp_path / "victim.txt"
    victim.write_text("precious")
    mine.symlink_to(victim)
    assert scenes(out) == EXIT_BAD_INPUT
    assert victim.read_text() == "precious" and mine.is_symlink()


def test_scenes_regenerated_into_their_folder_replace_only_wmms(quick_scenes, tmp_path):
    out = tmp_path / "s"
    assert scenes(out) == EXIT_OK and scenes(out, seed=1) == EXIT_OK
    names = {"scene_paper_1_000.yaml", "scene_paper_1_001.yaml"}
    manifest = json.loads((out / ".wmm-scenes.json").read_text())
    assert set(manifest["files"]) == names
    assert set(os.listdir(out)) == {*names, ".wmm-scenes.json", ".wmm-scenes.lock"}
    assert scenes(out, seed=2) == EXIT_OK  # more scenes into the same folder
    assert len(json.loads((out / ".wmm-scenes.json").read_text())["files"]) == 4


def test_an_interrupted_write_leaves_no_temporary_and_the_old_file(tmp_path, monkeypatch):
    folder = OwnedFolder(tmp_path / "s", "scenes", "--out")
    with folder.open():
        folder.write("a.yaml", "old")
    real_replace = os.replace

    def interrupted(src, dst, **dir_fds):
        if str(dst) == "a.yaml":
            raise KeyboardInterrupt
        return real_replace(src, dst, **dir_fds)

    monkeypatch.setattr(os, "replace", interrupted)
    with folder.open(), pytest.raises(KeyboardInterrupt):
        folder.write("a.yaml", "new")
    assert (tmp_path / "s" / "a.yaml").read_text() == "old"
    assert sorted(os.listdir(tmp_path / "s")) == [".wmm-scenes.json", ".wmm-scenes.lock", "a.yaml"]


def test_temporary_files_of_a_killed_writer_are_removed_and_a_live_ones_kept(tmp_path):
    folder = OwnedFolder(tmp_path / "s", "scenes", "--out")
    with folder.open():
        folder.write("a.yaml", "x")
    dead = tmp_path / "s" / ".a.yaml.wmm-999999999-0123456789abcdef.tmp"
    dead.write_text("half")
    live = tmp_path / "s" / f".a.yaml.wmm-{os.getpid()}-0123456789abcdef.tmp"
    live.write_text("being written")
    with folder.open():
        pass
    assert not dead.exists() and live.exists()


SCENE_NAMES = ("scene_paper_1_000.yaml", "scene_paper_1_001.yaml", "notes.txt")


@settings(
    max_examples=40,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(
    planted=st.dictionaries(st.sampled_from(SCENE_NAMES), st.sampled_from(KINDS[1:]), max_size=2),
    manifest=st.sampled_from(("absent", "lists-all", "lists-none", "garbage", "link")),
)
def test_scenes_into_any_folder_leave_every_file_outside_as_it_was(quick_scenes, planted, manifest):
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        outside = root / "outside"
        outside.mkdir()
        (outside / "victim.txt").write_text("precious")
        (outside / "victim_dir").mkdir()
        out = root / "s"
        out.mkdir()
        for name, kind in planted.items():
            p = out / name
            if kind == "file":
                p.write_text("the user's own")
            elif kind == "dir":
                p.mkdir()
            else:
                p.symlink_to(outside / ("victim.txt" if kind == "link-file" else "victim_dir"))
        m = out / ".wmm-scenes.json"
        listed = set(SCENE_NAMES) if manifest == "lists-all" else set()
        if manifest in ("lists-all", "lists-none"):
            m.write_text(
                json.dumps({"written_by": "wmm", "kind": "scenes", "files": sorted(listed)})
            )
        elif manifest == "garbage":
            m.write_text("[")
        elif manifest == "link":
            m.symlink_to(outside / "victim.txt")
        before_outside, before = snapshot(outside), snapshot(out)
        with contextlib.redirect_stderr(io.StringIO()), contextlib.redirect_stdout(io.StringIO()):
            code = scenes(out)
        assert code in ALLOWED
        assert snapshot(outside) == before_outside
        after = snapshot(out)
        clean = manifest in ("absent", "lists-all", "lists-none") and all(
            kind == "file" and name in listed for name, kind in planted.items()
        )
        if clean:  # nothing that is not wmm's: written, the manifest listing the scenes
            assert code == EXIT_OK
            assert set(SCENE_NAMES[:2]) <= set(json.loads(m.read_text())["files"])
        else:  # a link, a folder, a stranger or a tampered manifest: nothing written
            assert code == EXIT_BAD_INPUT and after == before
