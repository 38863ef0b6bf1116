"""Reading mesh files (STL, OBJ, PLY, Collada ``.dae``, ...) with trimesh: one place for both
the collision layer (convex hulls) and the viewer (triangles)."""

from __future__ import annotations

from pathlib import Path

__all__ = ["read_mesh"]


def read_mesh(path: str | Path):
    """The file ``path`` as one ``trimesh.Trimesh`` (scenes are merged).

    trimesh is imported here, on first use: with pycollada it takes ~0.3 s.

    Raises:
        ValueError: the file is missing or trimesh cannot read it (the message
            names the file); callers re-raise it as their layer's error.
    """
    import trimesh

    if not Path(path).is_file():
        raise ValueError(f"mesh file not found: {path}")
    try:
        return trimesh.load(path, force="mesh")
    except Exception as exc:  # trimesh raises a zoo of loader errors
        raise ValueError(f"{path}: trimesh cannot load this mesh: {exc}") from exc
