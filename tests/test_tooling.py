"""The code checks CI runs, as tests of the suite (``.ci/run`` runs the README's test command
and nothing else): ruff's lint and format, mypy on ``wmm/``, and no history in the code.

Each check runs the installed tool on the repository with its configuration in
pyproject.toml, and fails with the tool's own report.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent


def _run(args: list[str], timeout: float = 600.0) -> subprocess.CompletedProcess:
    return subprocess.run(
        args, cwd=REPO, capture_output=True, text=True, timeout=timeout, check=False
    )


def _tool(name: str) -> list[str]:
    """The tool of this interpreter's environment (``python -m name``), else one on PATH."""
    probe = _run([sys.executable, "-m", name, "--version"], timeout=60)
    if probe.returncode == 0:
        return [sys.executable, "-m", name]
    found = shutil.which(name)
    if found is None:
        pytest.fail(f"{name} is not installed: pip install '.[test]' installs it")
    return [found]


def test_ruff_check() -> None:
    out = _run([*_tool("ruff"), "check", "--no-cache", "."])
    assert out.returncode == 0, out.stdout + out.stderr


def test_ruff_format() -> None:
    out = _run([*_tool("ruff"), "format", "--check", "--no-cache", "."])
    assert out.returncode == 0, out.stdout + out.stderr


def test_mypy() -> None:
    # The configuration ([tool.mypy] in pyproject.toml) names the files: wmm/.
    out = _run([*_tool("mypy"), "--no-incremental"])
    assert out.returncode == 0, out.stdout + out.stderr


#: History written into the code: an issue number, a benchmark run's number, a generated
#: scene's id (comments say why, not when: ../shared/STYLE.md), and commit hashes below.
_HISTORY = (
    (re.compile(r"\bissues? #?\d+", re.IGNORECASE), "an issue number"),
    (re.compile(r"\brun \d+\b(?! (?:s|ms|times|scenes|runs|steps|samples)\b)"), "a run number"),
    (re.compile(r"\bscene_[a-z]+_\d{8}_\d+"), "a benchmark scene's id"),
)
#: A word of 7-40 hexadecimal digits with a letter and a digit in it, not a 0x literal.
_HEX = re.compile(r"(?<![0-9A-Za-z_])(?<!0x)[0-9a-f]{7,40}(?![0-9A-Za-z_])")


def _history_lines(text: str) -> list[tuple[int, str, str]]:
    found = []
    for i, line in enumerate(text.splitlines(), 1):
        what = next((w for pattern, w in _HISTORY if pattern.search(line)), None)
        if what is None and any(
            re.search(r"[a-f]", m) and re.search(r"[0-9]", m) for m in _HEX.findall(line)
        ):
            what = "a commit hash"
        if what is not None:
            found.append((i, what, line.strip()))
    return found


def test_no_history_in_code() -> None:
    """No issue numbers, commit hashes, run numbers or scene ids under wmm/."""
    bad = []
    for path in sorted((REPO / "wmm").rglob("*.py")):
        for i, what, line in _history_lines(path.read_text(encoding="utf-8")):
            bad.append(f"{path.relative_to(REPO)}:{i}: {what}: {line}")
    assert not bad, "history in the code (it belongs in commit messages):\n" + "\n".join(bad)


@pytest.mark.parametrize(
    ("line", "flagged"),
    [
        ("# the route guide (issue 12)", True),
        ("# measured on ec0e2ad", True),
        ("# see commit 1df51fa", True),
        ("# docs/performance.md, run 16", True),
        ("# scene_paper_20261218_037 fell through", True),
        ("# run 10 times", False),
        ("x = 0x1f2e3d4c  # a mask", False),
        ("# the GA runs at the start", False),
        ("sha = hashlib.sha256(text).hexdigest()[:16]", False),
    ],
)
def test_history_patterns(line: str, flagged: bool) -> None:
    """The patterns find what they are for and leave ordinary code alone."""
    assert bool(_history_lines(line)) is flagged
