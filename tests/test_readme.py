"""The README's quick start and .ci/run agree."""

from __future__ import annotations

import re


def _commands(readme: str) -> list[str]:
    block = re.search(r"## Quick start.*?```bash\n(.*?)```", readme, re.S)
    assert block, "README has no quick-start bash block"
    return [
        line for line in block.group(1).splitlines() if line.strip() and not line.startswith("#")
    ]


def test_two_commands_and_ci_runs_the_test_command(repo):
    commands = _commands((repo / "README.md").read_text())
    assert len(commands) == 2, commands
    ci = (repo / ".ci" / "run").read_text()
    assert commands[1] in ci.splitlines(), "'.ci/run' must run the README's test command verbatim"
    assert "pytest" in commands[1]
