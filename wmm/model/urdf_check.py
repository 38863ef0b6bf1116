"""Checks of a URDF file before a URDF reader sees it: what Pinocchio's parser (urdfdom)
would only print on stderr, or read as something else (a NaN mass as 0 kg)."""

from __future__ import annotations

import contextlib
import math
import os
import sys
import tempfile
from collections import Counter
from collections.abc import Iterator
from pathlib import Path

from ..errors import ModelError

__all__ = ["CapturedText", "captured_stderr", "check_urdf_file"]


class CapturedText:
    """What was written to the process's stderr inside :func:`captured_stderr`."""

    text: str = ""


@contextlib.contextmanager
def captured_stderr() -> Iterator[CapturedText]:
    """Capture file descriptor 2 (C and C++ code write there, not to ``sys.stderr``) into a
    temporary file for the duration of the block; ``.text`` holds it afterwards. The
    block's own exceptions pass through."""
    out = CapturedText()
    try:
        sys.stderr.flush()
    except (AttributeError, OSError, ValueError):
        pass
    try:
        saved = os.dup(2)
    except OSError:  # no fd 2 (an embedded interpreter): nothing to capture
        yield out
        return
    with tempfile.TemporaryFile() as tmp:
        os.dup2(tmp.fileno(), 2)
        try:
            yield out
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            tmp.seek(0)
            out.text = tmp.read().decode("utf-8", "replace")


#: The numeric attributes of a URDF, by element.
_URDF_NUMBERS = {
    "mass": ("value",),
    "inertia": ("ixx", "ixy", "ixz", "iyy", "iyz", "izz"),
    "origin": ("xyz", "rpy"),
    "axis": ("xyz",),
    "limit": ("lower", "upper", "effort", "velocity"),
    "dynamics": ("damping", "friction"),
    "box": ("size",),
    "cylinder": ("radius", "length"),
    "sphere": ("radius",),
    "mesh": ("scale",),
}


def check_urdf_file(path: Path) -> None:
    """Refuse a URDF with a NaN or infinite number, or a negative mass, naming its link or
    joint (Pinocchio's URDF parser printed an error for ``nan`` on stderr and loaded the
    mass as 0 kg), whose joints name links it does not have (printed on stderr too), or
    whose joints do not form one tree (:func:`_check_tree`). What does not parse as a
    number at all, the URDF readers refuse themselves.

    Raises:
        ModelError: naming the file, the link or joint, and the value.
    """
    import xml.etree.ElementTree as ET

    try:
        root = ET.parse(path).getroot()
    except (ET.ParseError, OSError) as exc:
        raise ModelError(f"{path}: not valid XML: {exc}") from None
    # The tree: Pinocchio's parser prints its own errors on stderr for these.
    links = [el.get("name") for el in root.findall("link")]
    known = set(links)  # a set: a URDF of 100,000 links is checked in linear time
    if len(known) < len(links):
        twice = sorted(n for n, k in Counter(links).items() if k > 1 and n is not None)
        what = repr(twice[0]) if twice else "without a name"
        raise ModelError(f"{path}: link {what} is defined more than once")
    for joint in root.findall("joint"):
        for end in ("parent", "child"):
            el = joint.find(end)
            name = None if el is None else el.get("link")
            if name not in known:
                raise ModelError(
                    f"{path}: joint {joint.get('name')!r}: its {end} link {name!r} is not a link "
                    "of the URDF"
                )
    _check_tree(path, links, root.findall("joint"))
    for kind in ("link", "joint"):
        for owner in root.findall(kind):
            for el in owner.iter():
                for attr in _URDF_NUMBERS.get(el.tag, ()):
                    text = el.get(attr)
                    if text is None:
                        continue
                    try:
                        values = [float(x) for x in text.split()]
                    except ValueError:
                        continue
                    bad = not all(math.isfinite(x) for x in values) or (
                        el.tag == "mass" and values and values[0] < 0.0
                    )
                    if bad:
                        raise ModelError(
                            f'{path}: {kind} {owner.get("name")!r}: <{el.tag} {attr}="{text[:40]}">'
                            f" must be {'a mass >= 0' if el.tag == 'mass' else 'finite'} [SI units]"
                        )


def _check_tree(path: Path, links: list[str | None], joints: list) -> None:
    """Refuse joints that do not form one tree: a link that is the child of two joints, a
    loop, or links that no joint connects to the others. Pinocchio's parser walks the
    joints from the root without remembering where it has been, so a loop took it down
    with a segmentation fault; urdfdom takes the last of two parents and reports a missing
    body, or a wheel count, far from the cause. Every joint's links are known to exist.
    """
    names = [j.get("name") for j in joints]
    seen: set = set()
    for name in names:
        if name in seen:
            raise ModelError(f"{path}: joint {name!r} is defined more than once")
        seen.add(name)
    parent_of: dict[str, tuple[str, str]] = {}  # child link -> (parent link, joint)
    for joint in joints:
        name = joint.get("name")
        parent = joint.find("parent").get("link")
        child = joint.find("child").get("link")
        if parent == child:
            raise ModelError(
                f"{path}: joint {name!r} joins link {child!r} to itself (a loop): a joint's "
                "parent and child must be two links"
            )
        if child in parent_of:
            first, through = parent_of[child]
            raise ModelError(
                f"{path}: joint {name!r} makes link {child!r} a child twice (of {first!r} "
                f"through {through!r} and of {parent!r} through {name!r}): a link has at most "
                "one parent joint (the joints must form a tree)"
            )
        parent_of[child] = (parent, name)
    # Every link has at most one parent: walking up from any link ends at a root or
    # comes back to a link of the same walk (a loop). Iterative: a chain of 100,000 links
    # is walked in linear time without recursion.
    order = {n: i for i, n in reversed(list(enumerate(links)))}
    done: set[str] = set()
    for start in links:
        walk: list[str] = []
        on_walk: dict[str, int] = {}
        link = start
        while link is not None and link not in done:
            if link in on_walk:
                cycle = walk[on_walk[link] :][::-1]  # parent -> child order
                head = min(range(len(cycle)), key=lambda i: order[cycle[i]])
                cycle = cycle[head:] + cycle[:head]  # from the link first in the file
                ring = [*cycle, cycle[0]]
                joints_on = [repr(parent_of[c][1]) for c in ring[1:]]
                if len(cycle) > 8:  # a loop of 100,000 links is not printed whole
                    ring = [*ring[:4], f"... ({len(cycle) - 5} more)", *ring[-2:]]
                    joints_on = [*joints_on[:3], "...", joints_on[-1]]
                raise ModelError(
                    f"{path}: the joints form a loop: {' -> '.join(ring)} (joints "
                    f"{', '.join(joints_on)}): the joints must form a tree"
                )
            on_walk[link] = len(walk)
            walk.append(link)
            link = parent_of.get(link, (None,))[0]
        done.update(walk)
    roots = [n for n in links if n not in parent_of]
    if len(roots) > 1:
        shown = ", ".join(repr(r) for r in roots[:5]) + (", ..." if len(roots) > 5 else "")
        raise ModelError(
            f"{path}: {len(roots)} links are the child of no joint ({shown}): the joints must "
            f"connect every link to one root link; link {roots[1]!r} is not connected to "
            f"{roots[0]!r}"
        )
