"""The README's quick start: two commands, the second the one .ci/run runs; a page a new
user reads in a few minutes (its code blocks run in tests/test_docs.py)."""

from __future__ import annotations

import re

COMMANDS = [
    "python3 -m pip install . && wmm run scenarios/imece2014.yaml",
    'python3 -m pip install ".[test]" && python3 -m pytest',
]


def _commands(readme: str) -> list[str]:
    block = re.search(r"## Quick start.*?```bash\n(.*?)```", readme, re.S)
    assert block, "README has no quick-start bash block"
    return [
        line for line in block.group(1).splitlines() if line.strip() and not line.startswith("#")
    ]


def test_two_commands_and_ci_runs_the_test_command(repo):
    commands = _commands((repo / "README.md").read_text())
    assert commands == COMMANDS
    ci = (repo / ".ci" / "run").read_text()
    assert commands[1] in ci.splitlines(), "'.ci/run' must run the README's test command verbatim"


def test_short_with_a_figure_and_no_history(repo):
    readme = (repo / "README.md").read_text()
    assert len(readme.splitlines()) <= 150
    figures = re.findall(r"!\[[^]]+\]\(([^)]+)\)", readme)
    assert figures and all((repo / f).is_file() for f in figures)
    # no timings, run numbers, commit hashes or issue numbers: those are CHANGELOG's
    for pattern in (
        r"\b\d+(\.\d+)? ?(min|s)\b.*\b(took|install)",
        r"\brun \d+\b",
        r"\b[0-9a-f]{7,40}\b",
        r"issue \d+",
    ):
        assert not re.search(pattern, readme, re.I), pattern


def test_links_point_at_files(repo):
    readme = (repo / "README.md").read_text()
    for target in re.findall(r"\]\(((?!https?:)[^)#]+)\)", readme):
        assert (repo / target).exists(), target
