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
    assert found | {"wmm._urdf"} == listed


def test_urdf_is_package_data(repo):
    config = tomllib.loads((repo / "pyproject.toml").read_text())
    assert config["tool"]["setuptools"]["package-dir"]["wmm._urdf"] == "urdf"
    assert (repo / "urdf" / "wmm.urdf").is_file()
