"""Compose a wheeled mobile manipulator from a base's URDF and an arm's, without xacro.

The base's links and joints are kept (less the subtrees named in ``drop``: the paper's
robot carries its own three-link arm, which :func:`compose` can take off), the arm's are
copied with a name prefix, and a fixed joint mounts the arm's root link on one of the
base's links at ``xyz`` [m] and ``rpy`` [rad] (URDF's fixed-axis roll, pitch, yaw).
References between joints (``<mimic joint=...>``) follow the prefix. Mesh files named
by a path relative to either URDF are written as absolute paths, so that the composed
file loads from wherever it is written; ``package://`` URIs are kept (wmm resolves them
against example-robot-data and the URDF's folders). ``<transmission>`` and ``<gazebo>``
elements are dropped: they describe a simulator's actuation, not the robot.

Example: the UR5 of example-robot-data on the paper's differential-drive platform::

    from wmm.model.compose import compose
    path = compose(
        "urdf/wmm.urdf", "example-robot-data:ur_description/urdf/ur5_robot.urdf",
        "ur5_on_wmm.urdf", parent_link="base_link", xyz=(0.1, 0.0, 0.25),
        drop=("link_1",), prefix="ur5_",
    )
    robot = wmm.Robot.from_urdf(path, ee_frame="ur5_tool0")
"""

from __future__ import annotations

import copy
import xml.etree.ElementTree as ET
from collections.abc import Iterable, Sequence
from pathlib import Path

from ..atomic import atomic_write_text
from ..errors import ModelError, format_choices
from ..resources import resolve_robot_path

__all__ = ["compose"]


def _read(spec: str | Path, what: str) -> tuple[Path, ET.Element]:
    path = resolve_robot_path(spec)
    try:
        root = ET.parse(path).getroot()
    except (ET.ParseError, OSError) as exc:
        raise ModelError(f"{what} {path}: not a readable URDF: {exc}") from None
    if root.tag != "robot":
        raise ModelError(f"{what} {path}: the root element is <{root.tag}>, not <robot>")
    return path, root


def _subtree(root: ET.Element, link: str) -> set[str]:
    """``link`` and every link below it, through the URDF's joints."""
    children: dict[str, list[str]] = {}
    for j in root.findall("joint"):
        parent, child = j.find("parent"), j.find("child")
        if parent is not None and child is not None:
            children.setdefault(parent.get("link", ""), []).append(child.get("link", ""))
    out, todo = set(), [link]
    while todo:
        name = todo.pop()
        if name not in out:
            out.add(name)
            todo.extend(children.get(name, ()))
    return out


def _root_link(root: ET.Element, path: Path) -> str:
    links = [el.get("name", "") for el in root.findall("link")]
    children = {c.get("link") for j in root.findall("joint") if (c := j.find("child")) is not None}
    roots = [n for n in links if n not in children]
    if len(roots) != 1:
        raise ModelError(
            f"arm {path}: expected one root link (a link that is no joint's child), found "
            f"{format_choices(roots)}"
        )
    return roots[0]


def _absolute_meshes(el: ET.Element, folder: Path) -> None:
    for mesh in el.iter("mesh"):
        name = mesh.get("filename", "")
        if name and "://" not in name and not Path(name).is_absolute():
            mesh.set("filename", str((folder / name).resolve()))


def _vector(values: Sequence[float], what: str) -> str:
    numbers = [float(x) for x in values]
    if len(numbers) != 3:
        raise ModelError(f"{what} must have 3 numbers, got {len(numbers)}")
    return " ".join(repr(x) for x in numbers)


def compose(
    base: str | Path,
    arm: str | Path,
    out: str | Path,
    *,
    parent_link: str,
    xyz: Sequence[float] = (0.0, 0.0, 0.0),
    rpy: Sequence[float] = (0.0, 0.0, 0.0),
    prefix: str = "arm_",
    drop: Iterable[str] = (),
    name: str | None = None,
) -> Path:
    """Write the URDF of ``arm`` mounted on ``base`` to ``out`` (module docstring); return
    the path written.

    Args:
        base: the base's URDF (a path, or ``example-robot-data:<path below robots/>``).
        arm: the arm's URDF (likewise); its one root link is mounted.
        out: the file to write (atomically; its folder must exist).
        parent_link: the base's link the arm is mounted on.
        xyz: (3,) [m] the arm root's position in ``parent_link``'s frame.
        rpy: (3,) [rad] its orientation (fixed-axis roll, pitch, yaw).
        prefix: put before every link and joint name of the arm (names must not clash).
        drop: links of the base removed with everything below them.
        name: the composed robot's name (default: ``<base name>_<arm name>``).

    Raises:
        ModelError: a file cannot be read, a link named here does not exist, the arm has
            no single root, or two names clash.
    """
    base_path, base_root = _read(base, "base")
    arm_path, arm_root = _read(arm, "arm")
    base_links = {el.get("name", "") for el in base_root.findall("link")}
    removed: set[str] = set()
    for link in drop:
        if link not in base_links:
            raise ModelError(
                f"base {base_path}: no link {link!r} to drop; links are: {format_choices(sorted(base_links))}"
            )
        removed |= _subtree(base_root, link)
    if parent_link not in base_links - removed:
        raise ModelError(
            f"base {base_path}: no link {parent_link!r} to mount the arm on; links are: "
            f"{format_choices(sorted(base_links - removed))}"
        )
    arm_top = _root_link(arm_root, arm_path)

    robot = ET.Element("robot", {"name": name or f"{base_root.get('name')}_{arm_root.get('name')}"})
    for el in base_root:
        if el.tag in ("transmission", "gazebo"):
            continue
        if el.tag == "link" and el.get("name") in removed:
            continue
        if el.tag == "joint":
            child = el.find("child")
            if child is not None and child.get("link") in removed:
                continue
        el = copy.deepcopy(el)
        _absolute_meshes(el, base_path.parent)
        robot.append(el)

    arm_joints = {j.get("name", "") for j in arm_root.findall("joint")}
    taken = {el.get("name") for el in robot if el.tag in ("link", "joint")}
    for el in arm_root:
        if el.tag in ("transmission", "gazebo"):
            continue
        el = copy.deepcopy(el)
        if el.tag in ("link", "joint"):
            el.set("name", prefix + el.get("name", ""))
            if el.get("name") in taken:
                raise ModelError(
                    f"the arm's {el.tag} {el.get('name')!r} clashes with the base's: choose another prefix"
                )
        if el.tag == "joint":
            for end in ("parent", "child"):
                ref = el.find(end)
                if ref is not None:
                    ref.set("link", prefix + ref.get("link", ""))
            mimic = el.find("mimic")
            if mimic is not None and mimic.get("joint") in arm_joints:
                mimic.set("joint", prefix + mimic.get("joint", ""))
        if el.tag == "material" and el.get("name") in taken:
            continue  # the base's material of the same name stands
        _absolute_meshes(el, arm_path.parent)
        robot.append(el)
    mount = ET.SubElement(robot, "joint", {"name": f"{prefix}mount", "type": "fixed"})
    ET.SubElement(mount, "parent", {"link": parent_link})
    ET.SubElement(mount, "child", {"link": prefix + arm_top})
    ET.SubElement(mount, "origin", {"xyz": _vector(xyz, "xyz"), "rpy": _vector(rpy, "rpy")})
    ET.indent(robot)
    text = '<?xml version="1.0"?>\n' + ET.tostring(robot, encoding="unicode") + "\n"
    return atomic_write_text(out, text)
