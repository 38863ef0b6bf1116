"""Every code block of README.md and docs/ runs, and what it prints is what the page says
(mink's test_docs habit); docs/results.md is what docs/make_results.py makes of the data.

The conventions a page follows:

* ```python: run. The blocks of one page run in order in one namespace, in a fresh
  folder that holds links to the repository's scenarios/, urdf/, examples/ and
  benchmarks/. A comment ``# -> text`` (after a statement or on a line of its own)
  is a line the block prints: the block's standard output must be exactly those lines.
* ```bash: each command is checked, not run: a ``wmm`` command must parse with wmm's
  own argument parser, a ``python3 -m MODULE`` must name an importable module, a
  ``python3 FILE`` an existing file; any other program must be on the PATH.
* ```yaml: parsed (safe YAML); docs/scenarios.md's own tests validate its scenarios.
* ```text, or a fence without a language: shown, not run (output, a synopsis, a table);
  except a ```text block whose first line is ``$ wmm ...``: a terminal session, run
  (after the page's Python blocks, in their folder) and compared line by line: each
  ``$ wmm ...`` is followed by what it prints (stderr, then stdout), each ``$ echo $?``
  by the last command's exit code.
* ``<!-- docs-test: skip (why) -->`` on the line before a fence: not run, for the
  reason given (a browser, a display, a long run).
"""

from __future__ import annotations

import contextlib
import importlib.util
import io
import os
import re
import shlex
import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest
import yaml

REPO = Path(__file__).resolve().parent.parent
PAGES = ["README.md", *sorted(str(p.relative_to(REPO)) for p in (REPO / "docs").rglob("*.md"))]
LANGUAGES = {"python", "bash", "yaml", "text", ""}
_FENCE = re.compile(
    r"^(?P<indent>[ \t]*)```(?P<lang>[\w-]*)[^\n]*\n(?P<body>.*?)^(?P=indent)```[ \t]*$",
    re.S | re.M,
)
_SKIP = re.compile(r"<!--\s*docs-test:\s*skip\s*\((?P<why>[^)]+)\)\s*-->\s*$")
_EXPECT = re.compile(r"#\s*->\s?(.*)$")


@dataclass(frozen=True)
class Block:
    page: str
    line: int
    lang: str
    code: str
    skip: str | None


def blocks(page: str) -> list[Block]:
    text = (REPO / page).read_text(encoding="utf-8")
    out = []
    for m in _FENCE.finditer(text):
        line = text.count("\n", 0, m.start()) + 1
        before = text[: m.start()].rstrip("\n").rsplit("\n", 1)[-1]
        skip = _SKIP.search(before)
        body = "\n".join(
            ln[len(m.group("indent")) :] if ln.startswith(m.group("indent")) else ln
            for ln in m.group("body").splitlines()
        )
        out.append(Block(page, line, m.group("lang"), body, skip.group("why") if skip else None))
    return out


def _workdir(tmp_path: Path) -> Path:
    for name in ("scenarios", "urdf", "examples", "benchmarks"):
        (tmp_path / name).symlink_to(REPO / name, target_is_directory=True)
    return tmp_path


def expected_output(code: str) -> list[str]:
    return [m.group(1).rstrip() for m in map(_EXPECT.search, code.splitlines()) if m]


@pytest.mark.parametrize("page", PAGES)
def test_blocks_are_labelled(page):
    for b in blocks(page):
        assert b.lang in LANGUAGES, f"{page}:{b.line}: ```{b.lang} is none of {sorted(LANGUAGES)}"
        if b.lang in ("text", ""):
            assert not re.search(r"^(import |from \S+ import |>>> )", b.code, re.M), (
                f"{page}:{b.line}: Python in a block that is not run: label it ```python"
            )


@pytest.mark.parametrize("page", [p for p in PAGES if any(b.lang == "python" for b in blocks(p))])
def test_python_blocks_run_and_print_what_the_page_says(page, tmp_path, monkeypatch):
    monkeypatch.chdir(_workdir(tmp_path))
    namespace: dict = {"__name__": "__docs__"}
    for b in blocks(page):
        if b.lang != "python" or b.skip:
            continue
        out = io.StringIO()
        with contextlib.redirect_stdout(out):
            exec(compile(b.code, f"{page}:{b.line}", "exec"), namespace)
        printed = [line.rstrip() for line in out.getvalue().splitlines()]
        assert printed == expected_output(b.code), f"{page}:{b.line} printed:\n{out.getvalue()}"


def _commands(code: str) -> list[list[str]]:
    joined = re.sub(r"\\\n\s*", " ", code)
    cmds = []
    for line in joined.splitlines():
        line = line.split(" #", 1)[0].strip()
        if not line or line.startswith("#"):
            continue
        for part in re.split(r"\s*(?:&&|\|\||;|\|)\s*", line):
            if part:
                cmds.append(shlex.split(part))
    return cmds


def _check_command(argv: list[str], where: str) -> None:
    from wmm.cli import build_parser

    prog, args = argv[0], argv[1:]
    if prog == "wmm":
        try:
            with (
                contextlib.redirect_stdout(io.StringIO()),
                contextlib.redirect_stderr(io.StringIO()) as err,
            ):
                build_parser().parse_args(args)
        except SystemExit as exc:
            assert exc.code in (0, None), (
                f"{where}: `wmm {shlex.join(args)}` does not parse: {err.getvalue()}"
            )
    elif prog in ("python", "python3"):
        if args[:1] == ["-m"]:
            assert importlib.util.find_spec(args[1]) is not None, f"{where}: no module {args[1]}"
        else:
            assert (REPO / args[0]).is_file(), f"{where}: no file {args[0]}"
    elif prog == "pip":
        assert importlib.util.find_spec("pip") is not None
    else:
        assert shutil.which(prog), f"{where}: `{prog}` is not a program on the PATH"


@pytest.mark.parametrize("page", [p for p in PAGES if any(b.lang == "bash" for b in blocks(p))])
def test_shell_commands_exist(page):
    for b in blocks(page):
        if b.lang == "bash" and not b.skip:
            for argv in _commands(b.code):
                _check_command(argv, f"{page}:{b.line}")


@pytest.mark.parametrize("page", [p for p in PAGES if any(b.lang == "yaml" for b in blocks(p))])
def test_yaml_blocks_parse(page):
    for b in blocks(page):
        if b.lang == "yaml" and not b.skip:
            yaml.safe_load(b.code)  # raises on a block that is not YAML


def test_the_convention_is_tested():
    assert expected_output("print(1)  # -> 1\n# -> two\nx = 3") == ["1", "two"]
    assert _commands("wmm run a.yaml --out b  # c\nx && y \\\n  --z") == [
        ["wmm", "run", "a.yaml", "--out", "b"],
        ["x"],
        ["y", "--z"],
    ]
    with pytest.raises(AssertionError, match="does not parse"):
        _check_command(["wmm", "run", "--no-such-flag", "x.yaml"], "here")


def test_results_page_is_what_the_data_give(tmp_path):
    """docs/results.md is the output of docs/make_results.py on docs/data/*.csv."""
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    proc = subprocess.run(
        [sys.executable, str(REPO / "docs" / "make_results.py"), "--check"],
        capture_output=True, text=True, env=env, timeout=300,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stdout + proc.stderr
    spec = importlib.util.spec_from_file_location("make_results", REPO / "docs" / "make_results.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    _, plots = module.render()
    committed = {p.name for p in (REPO / "docs" / "img" / "results").glob("*.png")}
    assert set(plots) == committed, "run python docs/make_results.py"
    assert all(png[:8] == b"\x89PNG\r\n\x1a\n" for png in plots.values())


def test_every_page_is_in_the_site():
    """mkdocs.yml's nav lists every page of docs/ (mkdocs build --strict refuses links
    to pages it does not build)."""
    nav = (REPO / "mkdocs.yml").read_text(encoding="utf-8")
    for page in PAGES:
        # docs/data/ holds the measurements and how they were made, not pages of the site
        # (mkdocs.yml's exclude_docs)
        if page.startswith("docs/") and not page.startswith("docs/data/"):
            assert page.removeprefix("docs/") in nav, f"{page} is not in mkdocs.yml's nav"


def test_docstrings_become_markdown_for_the_api_reference():
    """docs/griffe_rst.py: the docstrings' RST roles, math and code blocks in Markdown."""
    spec = importlib.util.spec_from_file_location("griffe_rst", REPO / "docs" / "griffe_rst.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    text = module.rst_to_markdown(
        "See :func:`~wmm.scenario.build` and :class:`Scene`, :math:`x^2`.\n\n"
        ".. math::\n\n    U = x^2\n\nThen\n\n.. code-block:: yaml\n\n    a: 1\n"
    )
    assert text.splitlines()[0] == "See `build` and `Scene`, $x^2$."
    assert "$$\nU = x^2\n$$" in text
    assert "```yaml\na: 1\n```" in text


#: What a page of history would hold: issue and run numbers, commit hashes, dates. The
#: history is in git and CHANGELOG.md; a page states what is true now.
_HISTORY = re.compile(
    r"\b[Ii]ssue \d+\b|\b[Rr]uns? \d+\b(?!\.\d)|(?<![.\w])(?=[0-9a-f]*[a-f])(?=[0-9a-f]*\d)[0-9a-f]{7,40}\b"
    r"|\b20\d\d-[01]\d-[0-3]\d\b"
)


@pytest.mark.parametrize("page", PAGES)
def test_pages_are_no_diary(page):
    text = (REPO / page).read_text(encoding="utf-8")
    found = [
        f"{page}:{text.count(chr(10), 0, m.start()) + 1}: {m.group(0)!r}"
        for m in _HISTORY.finditer(text)
    ]
    assert not found, "history on a page: " + "; ".join(found)


def test_the_diary_pattern():
    for history in ("issue 13", "run 17", "commit 6b77007", "on 2026-12-16"):
        assert _HISTORY.search(history), history
    for fact in ("4.29497e9", "run 1.9 m ahead", "seed 20261216", "250 runs"):
        assert not _HISTORY.search(fact), fact


def test_the_site_builds_with_warnings_as_errors(tmp_path):
    """`mkdocs build --strict`: every page, link and docstring of the API reference
    renders without a warning (a docstring that breaks Google style fails here)."""
    if (
        importlib.util.find_spec("mkdocs") is None
        or importlib.util.find_spec("mkdocstrings") is None
    ):
        pytest.fail('mkdocs is not installed: pip install ".[test]" installs it (the docs extra)')
    proc = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(tmp_path / "site")],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=600,
        env={**os.environ, "PYTHONPATH": str(REPO), "NO_MKDOCS_2_WARNING": "1"},
    )
    assert proc.returncode == 0, proc.stderr[-4000:]
    assert (tmp_path / "site" / "api" / "scenario" / "index.html").is_file()


_PATH = re.compile(
    r"(?<![\w/.-])((?:tests|wmm|benchmarks|scenarios|examples|urdf|docs)/[\w./-]+"
    r"\.(?:py|yaml|urdf|md|csv|json))"
)


@pytest.mark.parametrize("page", PAGES)
def test_files_and_tests_a_page_names_exist(page):
    """A path of this repository or a test's name that a page cites is there (HTML
    comments, notes for the page's editors, aside)."""
    text = re.sub(r"<!--.*?-->", "", (REPO / page).read_text(encoding="utf-8"), flags=re.S)
    missing = [p for p in _PATH.findall(text) if not (REPO / p).exists()]
    defined = set()  # test functions and test modules
    for path in (REPO / "tests").rglob("*.py"):
        defined |= {path.stem, *re.findall(r"def (test_\w+)", path.read_text(encoding="utf-8"))}
    missing += [t for t in re.findall(r"\b(test_\w+)\b", text) if t not in defined]
    assert not missing, f"{page} names what is not there: {sorted(set(missing))}"


def _sessions(page: str) -> list[Block]:
    return [b for b in blocks(page) if b.lang == "text" and b.code.startswith("$ wmm ")]


def _session_lines(text: str, share: str) -> list[str]:
    """``text``'s lines as a page shows them: example-robot-data's folder as ``...``,
    and the residuals of ``wmm check``'s finite-difference checks (round-off, which
    depends on the CPU's BLAS kernels) as ``<x>``."""
    text = text.replace(share, "...")
    text = re.sub(
        r"(worst (?:relative error|residual|relative symmetric part)) \S+", r"\1 <x>", text
    )
    return [line.rstrip() for line in text.splitlines()]


@pytest.mark.parametrize("page", [p for p in PAGES if _sessions(p)])
def test_terminal_sessions_print_what_the_page_says(page, tmp_path, monkeypatch):
    from wmm.resources import example_robot_data_share

    share = str(example_robot_data_share())
    monkeypatch.chdir(_workdir(tmp_path))
    namespace: dict = {"__name__": "__docs__"}
    for b in blocks(page):  # the files the sessions use (a composed URDF)
        if b.lang == "python" and not b.skip:
            with contextlib.redirect_stdout(io.StringIO()):
                exec(compile(b.code, f"{page}:{b.line}", "exec"), namespace)
    env = {**os.environ, "PYTHONPATH": str(REPO), "COLUMNS": "200"}
    for b in _sessions(page):
        expected: list[str] = []
        printed: list[str] = []
        code = None
        for chunk in re.split(r"^\$ ", b.code, flags=re.M)[1:]:
            command, *lines = chunk.splitlines()
            expected += [f"$ {command}", *_session_lines("\n".join(lines), share)]
            printed.append(f"$ {command}")
            if command == "echo $?":
                printed.append(str(code))
                continue
            argv = shlex.split(command)
            assert argv[0] == "wmm", f"{page}:{b.line}: {command}: only wmm commands are run"
            proc = subprocess.run(
                [sys.executable, "-m", "wmm", *argv[1:]],
                capture_output=True, text=True, env=env, timeout=600,
            )  # fmt: skip
            code = proc.returncode
            printed += _session_lines(proc.stderr + proc.stdout, share)
        assert printed == expected, f"{page}:{b.line} printed:\n" + "\n".join(printed)


def test_the_session_convention():
    share = "/x/share"
    assert _session_lines("/x/share/example-robot-data/robots/a.urdf  \n", share) == [
        ".../example-robot-data/robots/a.urdf"
    ]
    assert _session_lines("worst residual 6.9e-18 m/s (tolerance 1e-09)", share) == [
        "worst residual <x> m/s (tolerance 1e-09)"
    ]


def test_the_exit_code_table_is_the_programs():
    """docs/cli.md's table of exit codes is wmm.cli.EXIT_CODES, row for row."""
    from wmm.cli import EXIT_CODES

    text = (REPO / "docs" / "cli.md").read_text(encoding="utf-8")
    table = text[text.index("| code | meaning |") :].split("\n\n", 1)[0].splitlines()[2:]
    rows = [tuple(cell.strip() for cell in row.strip("|").split("|", 1)) for row in table]
    assert rows == [(str(code), what) for code, what in EXIT_CODES.items()]
