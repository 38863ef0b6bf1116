"""pyproject.toml lists every subpackage (it must: the URDF folder is mapped as wmm._urdf)."""

from __future__ import annotations

import pytest

tomllib = pytest.importorskip("tomllib")  # Python >= 3.11


def test_every_subpackage_is_listed(repo):
    config = tomllib.loads((repo / "pyproject.toml").read_text())
    listed = set(config["tool"]["setuptools"]["packages"])
    found = {
        ".".join(p.parent.relative_to(repo).parts) for p in (repo / "wmm").rglob("__init__.py")
    }
    assert found | {"wmm._urdf", "wmm._scenarios"} == listed


def test_urdf_is_package_data(repo):
    config = tomllib.loads((repo / "pyproject.toml").read_text())
    assert config["tool"]["setuptools"]["package-dir"]["wmm._urdf"] == "urdf"
    assert (repo / "urdf" / "wmm.urdf").is_file()


def test_the_bench_runs_the_shipped_paper_scenario(repo, tmp_path):
    """`wmm bench --section end-to-end` writes the paper's scenario from what wmm ships
    (wmm._scenarios), with its URDF made absolute: it loads wherever wmm is installed, and it
    is the repository's scenario."""
    import yaml

    from wmm.bench.end_to_end import paper_scenario
    from wmm.resources import paper_urdf
    from wmm.scenario import load_scenario

    path = paper_scenario(tmp_path)
    sc = load_scenario(path)
    assert sc.robot.urdf == str(paper_urdf())
    shipped = yaml.safe_load((repo / "scenarios" / "imece2014.yaml").read_text())
    written = yaml.safe_load(path.read_text())
    assert {k: v for k, v in written.items() if k != "robot"} == {
        k: v for k, v in shipped.items() if k != "robot"
    }
    config = tomllib.loads((repo / "pyproject.toml").read_text())
    assert config["tool"]["setuptools"]["package-dir"]["wmm._scenarios"] == "scenarios"
