"""A griffe extension for the API reference: wmm's docstrings are Google style with
reStructuredText roles and ``.. math::`` blocks (as Sphinx reads them); mkdocstrings
renders Markdown. This turns the roles into inline code and the math into
arithmatex's ``$...$`` / ``$$...$$``, which MathJax typesets in the site."""

from __future__ import annotations

import re
import textwrap

import griffe

#: ``:func:`~wmm.scenario.build``` -> ```build```; ``:class:`Scene``` -> ```Scene```.
_ROLE = re.compile(r":(?:py:)?(?:func|class|meth|attr|data|mod|obj|exc|const):`(~?)([^`]+)`")
_MATH_ROLE = re.compile(r":math:`([^`]+)`")
_MATH_BLOCK = re.compile(r"^([ \t]*)\.\. math::[ \t]*(.*)$")
_CODE_BLOCK = re.compile(r"^([ \t]*)\.\. code-block::[ \t]*(\w*)[ \t]*$")


def _role(match: re.Match) -> str:
    target = match.group(2).strip()
    if "<" in target and target.endswith(">"):  # :class:`text <target>`
        target = target.split("<", 1)[0].strip()
    elif match.group(1):
        target = target.rsplit(".", 1)[-1]
    return f"`{target}`"


def _indented(lines: list[str], i: int, indent: str) -> tuple[list[str], int]:
    """The block indented deeper than ``indent`` from line ``i``, dedented; the next line."""
    block: list[str] = []
    while i < len(lines) and (
        not lines[i].strip() or len(lines[i]) - len(lines[i].lstrip()) > len(indent)
    ):
        block.append(lines[i])
        i += 1
    while block and not block[-1].strip():
        block.pop()
    return textwrap.dedent("\n".join(block)).splitlines(), i


def _code_blocks(text: str) -> str:
    lines = text.splitlines()
    out: list[str] = []
    i = 0
    while i < len(lines):
        m = _CODE_BLOCK.match(lines[i])
        if not m:
            out.append(lines[i])
            i += 1
            continue
        indent = m.group(1)
        body, i = _indented(lines, i + 1, indent)
        body = [line for line in body if line.strip() or out]
        while body and not body[0].strip():
            body.pop(0)
        out += [
            "",
            f"{indent}```{m.group(2)}",
            *(indent + line for line in body),
            f"{indent}```",
            "",
        ]
    return "\n".join(out)


def _math_blocks(text: str) -> str:
    lines = text.splitlines()
    out: list[str] = []
    i = 0
    while i < len(lines):
        m = _MATH_BLOCK.match(lines[i])
        if not m:
            out.append(lines[i])
            i += 1
            continue
        indent = m.group(1)
        body = [m.group(2)] if m.group(2).strip() else []
        block, i = _indented(lines, i + 1, indent)
        body += [line for line in block if line.strip() or body]
        body = [line for line in body if not line.strip().startswith(":label:")]
        out += ["", f"{indent}$$", *(indent + line for line in body), f"{indent}$$", ""]
    return "\n".join(out)


def rst_to_markdown(text: str) -> str:
    """The docstring ``text`` with its RST roles and math in Markdown."""
    text = _code_blocks(_math_blocks(text))
    text = _MATH_ROLE.sub(lambda m: f"${m.group(1)}$", text)
    text = _ROLE.sub(_role, text)
    return re.sub(r"(\S)::$", r"\1:", text, flags=re.M)  # "Example::" literal blocks


class RstToMarkdown(griffe.Extension):
    """Rewrite every docstring once it is loaded."""

    def on_object(self, *, obj: griffe.Object, **kwargs) -> None:
        if obj.docstring is not None:
            obj.docstring.value = rst_to_markdown(obj.docstring.value)
