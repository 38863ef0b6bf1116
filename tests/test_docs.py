"""The Python examples in the README and the docs run as written (mink's test_docs habit)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
#: Pages whose ```python blocks are complete programs (docs/viewer.md's need a simulation).
PAGES = [
    "README.md",
    "docs/model.md",
    "docs/planning.md",
    "docs/redundancy.md",
]  # collision.md: test_collision_docs.py


def _blocks(page: str) -> list[str]:
    return re.findall(r"```python\n(.*?)```", (REPO / page).read_text(), re.S)


@pytest.mark.parametrize("page", PAGES)
def test_python_examples_run(page, tmp_path, monkeypatch):
    blocks = _blocks(page)
    assert blocks, f"{page} has no python example"
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    for code in blocks:  # blocks of one page may build on each other
        exec(compile(code, f"{page} (example)", "exec"), namespace)
