"""A sweep with nothing left to run does no work: no scene generated, no run resolved or
run again; an edited sweep or scenario file, another --duration or --retry-failed with an
errored run is work again."""

from __future__ import annotations

import json

from helpers import free_scenario_text

import wmm.scenes
import wmm.sweep.spec
from wmm.cli import EXIT_OK, main


def _sweep(tmp_path):
    (tmp_path / "free.yaml").write_text(free_scenario_text(extra="outputs: {plots: false}\n"))
    (tmp_path / "s.yaml").write_text(
        "name: s\nscenarios: [free.yaml]\nmethods: {paper: {}}\n"
        "overrides: {simulation: {duration: 0.2}}\n"
    )
    return [
        "sweep",
        str(tmp_path / "s.yaml"),
        "--out",
        str(tmp_path / "out"),
        "--workers",
        "1",
        "-q",
    ]


def test_a_finished_sweep_is_not_loaded_again(tmp_path, monkeypatch, capsys):
    argv = _sweep(tmp_path)
    assert main(argv) == EXIT_OK
    report = (tmp_path / "out" / "report.md").read_bytes()
    capsys.readouterr()

    def no_loading(*args, **kwargs):
        raise AssertionError("the sweep was loaded again")

    monkeypatch.setattr("wmm.sweep.load_sweep", no_loading)
    monkeypatch.setattr("wmm.cli.load_sweep", no_loading, raising=False)
    assert main(argv) == EXIT_OK
    assert "nothing to run: 1 runs" in capsys.readouterr().out
    assert (tmp_path / "out" / "report.md").read_bytes() == report  # not rewritten


def test_an_edit_is_work_again(tmp_path, capsys):
    argv = _sweep(tmp_path)
    assert main(argv) == EXIT_OK
    text = (tmp_path / "free.yaml").read_text()
    (tmp_path / "free.yaml").write_text(text + "\n# edited\n")  # same runs, another file
    capsys.readouterr()
    assert main(argv) == EXIT_OK
    assert "nothing to run" not in capsys.readouterr().out  # loaded: the records are reused
    assert main([*argv, "--duration", "0.1"]) == EXIT_OK
    assert "nothing to run" not in capsys.readouterr().out
    sweep = json.loads((tmp_path / "out" / "sweep.json").read_text())
    assert sweep["fingerprint"] == wmm.sweep.spec.sweep_fingerprint(tmp_path / "s.yaml", 0.1)


def test_generated_scenes_are_not_made_again(tmp_path, monkeypatch, capsys):
    (tmp_path / "s.yaml").write_text(
        "name: g\nscenarios: [{generate: {count: 1, seed: 3, robot: paper}}]\n"
        "methods: {paper: {planner: {guide: none}}}\n"
        "overrides: {simulation: {duration: 0.2}, outputs: {plots: false}}\n"
    )
    argv = [
        "sweep",
        str(tmp_path / "s.yaml"),
        "--out",
        str(tmp_path / "out"),
        "--workers",
        "1",
        "-q",
    ]
    assert main(argv) == EXIT_OK
    capsys.readouterr()

    def no_scenes(*args, **kwargs):
        raise AssertionError("the scenes were generated again")

    monkeypatch.setattr(wmm.scenes, "generate", no_scenes)
    assert main(argv) == EXIT_OK
    assert "nothing to run: 1 runs" in capsys.readouterr().out
