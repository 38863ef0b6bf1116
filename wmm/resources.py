"""Where robot descriptions live: this package's ``urdf/`` and example-robot-data.

example-robot-data (6.x on PyPI) ships data only, no Python module: its robots are
installed under ``<site-packages>/cmeel.prefix/share/example-robot-data/robots/``
and their meshes are named ``package://example-robot-data/...``. Every lookup of
those files goes through :func:`example_robot_data_share`; nothing else in wmm
writes that path.

A robot path may be written as ``example-robot-data:<path below robots/>``, e.g.
``example-robot-data:tiago_description/robots/tiago_no_hand.urdf``.
"""

from __future__ import annotations

import functools
from importlib import metadata, resources
from pathlib import Path

from .errors import ModelError

__all__ = [
    "ERD_SCHEME",
    "example_robot_data_share",
    "package_dirs_for",
    "paper_scenario_text",
    "paper_urdf",
    "resolve_robot_path",
]

ERD_SCHEME = "example-robot-data:"
_ERD_DIST = "example-robot-data"
_ERD_SUBDIR = ("cmeel.prefix", "share")


@functools.cache
def example_robot_data_share() -> Path:
    """Return the ``share`` folder that holds ``example-robot-data/robots``.

    It is the folder that ``package://example-robot-data/...`` URIs resolve
    against (pass it to Pinocchio as a package dir).

    Raises:
        ModelError: example-robot-data is not installed, or its layout is not
            the one of the 6.x wheels.
    """
    try:
        dist = metadata.distribution(_ERD_DIST)
    except metadata.PackageNotFoundError as exc:
        raise ModelError(
            "example-robot-data is not installed; install it with "
            "'pip install example-robot-data' (it is a dependency of wmm)"
        ) from exc
    share = Path(str(dist.locate_file(Path(*_ERD_SUBDIR))))
    if not (share / "example-robot-data" / "robots").is_dir():
        raise ModelError(
            f"example-robot-data {dist.version} is installed but "
            f"{share / 'example-robot-data' / 'robots'} does not exist"
        )
    return share


def paper_urdf() -> Path:
    """Return the path of ``urdf/wmm.urdf``, the paper's robot, shipped with wmm.

    The repository's ``urdf/`` folder is installed as the package ``wmm._urdf``.
    """
    try:
        path = Path(str(resources.files("wmm._urdf") / "wmm.urdf"))
    except ModuleNotFoundError:  # running from a source tree that is not installed
        path = Path(__file__).resolve().parent.parent / "urdf" / "wmm.urdf"
    if not path.is_file():
        raise ModelError(f"the paper's URDF is missing: {path}")
    return path


def paper_scenario_text() -> str:
    """The text of ``scenarios/imece2014.yaml``, the paper's scenario, shipped with wmm (the
    repository's ``scenarios/`` folder is installed as the package ``wmm._scenarios``)."""
    try:
        return (resources.files("wmm._scenarios") / "imece2014.yaml").read_text(encoding="utf-8")
    except ModuleNotFoundError:  # running from a source tree that is not installed
        path = Path(__file__).resolve().parent.parent / "scenarios" / "imece2014.yaml"
        return path.read_text(encoding="utf-8")


def resolve_robot_path(spec: str | Path, base_dir: str | Path | None = None) -> Path:
    """Turn a robot path as users write it into an existing file path.

    Args:
        spec: A file path (absolute, or relative to ``base_dir``, else to the
            working directory), or ``example-robot-data:<path below robots/>``.
        base_dir: Folder that relative paths are taken from (a scenario file's
            folder), or ``None`` for the working directory.

    Raises:
        ModelError: The file does not exist; the message names the path tried.
    """
    text = str(spec)
    if text.startswith(ERD_SCHEME):
        rel = text[len(ERD_SCHEME) :].lstrip("/")
        robots = example_robot_data_share() / "example-robot-data" / "robots"
        path = robots / rel
        if not path.is_file():
            folders = sorted(p.name for p in robots.iterdir() if p.is_dir())
            raise ModelError(
                f"{text!r}: no file {path}; example-robot-data has these robots: "
                + ", ".join(folders)
            )
        return path
    path = Path(text).expanduser()
    if not path.is_absolute() and base_dir is not None:
        path = (Path(base_dir) / path).resolve()
    if path.is_dir():
        raise ModelError(f"{path} is a folder, not a URDF file")
    if not path.is_file():
        raise ModelError(f"URDF file not found: {path}")
    return path


def package_dirs_for(urdf_path: str | Path) -> list[str]:
    """Folders that ``package://`` URIs inside ``urdf_path`` may resolve against.

    The example-robot-data share folder (when installed) and the URDF's own
    folder and its parents, so ``package://<name>/...`` finds ``<name>/`` beside
    the file as ROS would.
    """
    dirs: list[str] = []
    try:
        dirs.append(str(example_robot_data_share()))
    except ModelError:
        pass
    parent = Path(urdf_path).resolve().parent
    for p in (parent, *parent.parents[:3]):
        dirs.append(str(p))
    return dirs
