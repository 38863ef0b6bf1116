"""The package's layers, read from its source: no module imports a higher layer, and none
reads another module's private (single-underscore) names.

The walk is static (``ast``): every ``import`` and ``from ... import`` anywhere in a
module (function-level imports and ``TYPE_CHECKING`` blocks included) counts, and so
does every attribute read ``x._name`` whose ``x`` is not ``self``/``cls``.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parent.parent / "wmm"

#: The layers, lowest first; a module may import its own layer and the layers of lower
#: ranks only (layers of one rank are independent: none imports another). The order is
#: what the code does:
#:   errors      imports nothing; interrupt (the program's Ctrl-C handler, installed
#:               before anything else is imported) imports nothing of wmm;
#:   validation  the field checks that pydantic runs for params, obstacles and the
#:               scenario file (errors and pydantic);
#:   the rest of the foundation imports errors and validation at most: params (validated parameter
#:               sets), resources (file locations), signals (StopSimulation, raised by the
#:               planner, caught by the simulator), meshes (mesh files, for collision and
#:               viz), progress (a progress bar), atomic (atomic output files and
#:               folders), and the package root ``wmm`` (at import
#:               time it loads only errors; its lazily loaded names resolve below to the
#:               modules that define them);
#:   model       URDF -> Pinocchio, kinematics, dynamics, measures (uses resources);
#:   collision   the robot's collision geometry is built from the model;
#:   task        the task types exchanged by reference sources, controllers and simulators
#:               (a controller reads the model's TaskTerms);
#:   check       a robot's checks before it runs (``wmm check``: model and self-collision);
#:   control, planning, redundancy, baselines
#:               each uses the model (planning and the baselines also collision) and the
#:               task types, none another: the planner takes the GA as a callable, the
#:               reactive-QP baseline is its own controller and reference source;
#:   sim         runs a controller (default: computed torque) on a reference source, and
#:               the kinematic preview runs a planner;
#:   scenario    wires all of the above from a YAML file;
#:   results, scenes
#:               results writes a scenario's outcome; scenes generates scenario files
#:               (checked as a run checks them: scenario, planning's route);
#:   viz, bench, sweep
#:               the viewer (reads results, rebuilds scenarios), the benchmarks (time
#:               model, collision, control, planning, redundancy and sim) and the
#:               sweeps (run scenarios on worker processes), independent of each other;
#:   cli         the command line, on top of everything;
#:   __main__    the program (``wmm``, ``python -m wmm``): the Ctrl-C handler, then cli.
LAYERS: list[set[str]] = [
    {"errors", "interrupt"},
    {"validation"},
    {"params", "resources", "signals", "meshes", "progress", "atomic", "logrelay", "wmm"},
    {"model"},
    {"collision"},
    {"task", "check"},
    {"control", "planning", "redundancy", "baselines"},
    {"sim"},
    {"scenario"},
    {"results", "scenes"},
    {"viz", "bench", "sweep"},
    {"cli"},
    {"__main__"},
]
RANK = {layer: rank for rank, layers in enumerate(LAYERS) for layer in layers}

#: Reads of another module's private names that are not yet removed, each
#: ``(importing module, "module.name" read)``. They are outside the lower layers; the
#: lead empties this list (issue 10).
ALLOWED_PRIVATE_READS: set[tuple[str, str]] = set()

#: Imports of a higher layer that are not yet removed, ``(importing module, imported
#: module)``: none.
ALLOWED_UPWARD_IMPORTS: set[tuple[str, str]] = set()


def _module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _is_package(path: Path) -> bool:
    return path.name == "__init__.py"


def _modules() -> dict[str, Path]:
    return {_module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


MODULES = _modules()


def _layer(module: str) -> str:
    """``wmm.model.kernel`` -> ``model``; ``wmm`` -> ``wmm`` (the root)."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "wmm"


def _lazy_names() -> dict[str, str]:
    """The root's lazily loaded names: ``{name: "wmm.<module>"}``, from its ``_LAZY``."""
    tree = ast.parse(MODULES["wmm"].read_text(encoding="utf-8"))
    for node in tree.body:
        if isinstance(node, ast.Assign) and any(
            isinstance(t, ast.Name) and t.id == "_LAZY" for t in node.targets
        ):
            return {k: f"wmm.{v}" for k, v in ast.literal_eval(node.value).items()}
    return {}


LAZY = _lazy_names()


#: The public API of named tuples, spelt with an underscore so as not to clash with fields.
NAMEDTUPLE_API = frozenset({"_fields", "_field_defaults", "_asdict", "_replace", "_make"})


def _is_private(name: str) -> bool:
    return (
        name.startswith("_")
        and not (name.startswith("__") and name.endswith("__"))
        and name not in NAMEDTUPLE_API
    )


def _base(module: str, path: Path, node: ast.ImportFrom) -> str:
    if not node.level:
        return node.module or ""
    package = module if _is_package(path) else module.rsplit(".", 1)[0]
    parts = package.split(".")
    parts = parts[: len(parts) - (node.level - 1)]
    return ".".join(parts + ([node.module] if node.module else []))


class Use:
    """One import or private read: where, what, and the line."""

    def __init__(self, module: str, line: int, target: str, name: str | None = None) -> None:
        self.module, self.line, self.target, self.name = module, line, target, name

    @property
    def what(self) -> str:
        """The module, or ``module.name``, used."""
        return self.target if self.name is None else f"{self.target}.{self.name}"

    def __repr__(self) -> str:
        return f"{MODULES[self.module].relative_to(PACKAGE.parent)}:{self.line}: {self.what}"


def _imports(module: str, path: Path, tree: ast.AST) -> list[Use]:
    """Every import of a wmm module: ``Use(target=module imported, name=name taken or None)``."""
    uses = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            uses += [
                Use(module, node.lineno, a.name)
                for a in node.names
                if a.name.split(".")[0] == "wmm"
            ]
        elif isinstance(node, ast.ImportFrom):
            base = _base(module, path, node)
            if base.split(".")[0] != "wmm":
                continue
            for a in node.names:
                sub = f"{base}.{a.name}"
                if sub in MODULES:  # ``from pkg import submodule``
                    uses.append(Use(module, node.lineno, sub))
                elif base == "wmm" and a.name in LAZY:
                    uses.append(Use(module, node.lineno, LAZY[a.name], a.name))
                else:
                    uses.append(Use(module, node.lineno, base, a.name))
    return uses


def _module_aliases(module: str, path: Path, tree: ast.AST) -> dict[str, str]:
    """Names bound to wmm modules (``import wmm.x as m``, ``from wmm import x``) and to
    other modules (``import os``: value ``""``, their privates are not wmm's)."""
    aliases = {}
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                wmm_module = a.name if a.name.split(".")[0] == "wmm" else ""
                if a.asname:
                    aliases[a.asname] = wmm_module
                else:
                    top = a.name.split(".")[0]
                    aliases[top] = "wmm" if top == "wmm" else ""
        elif isinstance(node, ast.ImportFrom):
            base = _base(module, path, node)
            for a in node.names:
                sub = f"{base}.{a.name}"
                if sub in MODULES:
                    aliases[a.asname or a.name] = sub
                elif base.split(".")[0] != "wmm":
                    aliases.setdefault(a.asname or a.name, "")
    return aliases


def _own_classes(tree: ast.AST) -> set[str]:
    return {n.name for n in ast.walk(tree) if isinstance(n, ast.ClassDef)}


def _own_objects(func: ast.AST, classes: set[str]) -> set[str]:
    """Names that a function binds to objects of this module's classes: parameters
    annotated with one, and results of calling one."""
    names = set()
    if isinstance(func, (ast.FunctionDef, ast.AsyncFunctionDef)):
        for arg in [*func.args.posonlyargs, *func.args.args, *func.args.kwonlyargs]:
            ann = arg.annotation
            if isinstance(ann, ast.Constant) and isinstance(ann.value, str):
                ann = ast.parse(ann.value, mode="eval").body
            if ann is not None and any(
                isinstance(n, ast.Name) and n.id in classes for n in ast.walk(ann)
            ):
                names.add(arg.arg)
    for node in ast.walk(func):
        if (
            isinstance(node, ast.Assign)
            and isinstance(node.value, ast.Call)
            and isinstance(node.value.func, ast.Name)
            and node.value.func.id in classes
        ):
            names |= {t.id for t in node.targets if isinstance(t, ast.Name)}
    return names


def _private_reads(module: str, path: Path, tree: ast.AST) -> list[Use]:
    """``from x import _y`` (x another wmm module) and ``obj._y`` (obj not ``self``/``cls``,
    not an object of this module's own classes, not a non-wmm module)."""
    uses = []
    for use in _imports(module, path, tree):
        if use.target != module and use.name is not None and _is_private(use.name):
            uses.append(use)
        private_parts = [i for i, p in enumerate(use.target.split(".")) if _is_private(p)]
        for i in private_parts:  # a private module is its package's
            owner = ".".join(use.target.split(".")[:i])
            if not (module == owner or module.startswith(owner + ".")):
                uses.append(Use(module, use.line, use.target))
    aliases = _module_aliases(module, path, tree)
    classes = _own_classes(tree)
    scopes = [tree] + [
        n for n in ast.walk(tree) if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef))
    ]
    own = {id(s): _own_objects(s, classes) for s in scopes}

    def visit(node: ast.AST, own_names: set[str]) -> None:
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            own_names = own_names | own[id(node)]
        if (
            isinstance(node, ast.Attribute)
            and isinstance(node.ctx, ast.Load)
            and _is_private(node.attr)
        ):
            value = node.value
            if isinstance(value, ast.Name):
                if value.id in ("self", "cls") or value.id in own_names:
                    pass
                elif value.id in aliases:
                    if aliases[value.id]:  # a wmm module's private name
                        uses.append(Use(module, node.lineno, aliases[value.id], node.attr))
                else:
                    uses.append(Use(module, node.lineno, value.id, node.attr))
            else:  # self.robot._x, f()._x: an object that is not this one
                uses.append(Use(module, node.lineno, ast.unparse(value), node.attr))
        for child in ast.iter_child_nodes(node):
            visit(child, own_names)

    visit(tree, own[id(tree)])
    return uses


def _parsed():
    for module, path in MODULES.items():
        yield module, path, ast.parse(path.read_text(encoding="utf-8"), filename=str(path))


def test_every_module_has_a_layer():
    unknown = sorted({_layer(m) for m in MODULES} - set(RANK))
    assert not unknown, f"modules outside the layer order (add them to LAYERS): {unknown}"


def test_no_module_imports_a_higher_layer():
    bad, allowed_seen = [], set()
    for module, path, tree in _parsed():
        own = _layer(module)
        for use in _imports(module, path, tree):
            other = _layer(use.target)
            if other == own or RANK[other] < RANK[own]:
                continue
            if (module, use.target) in ALLOWED_UPWARD_IMPORTS:
                allowed_seen.add((module, use.target))
                continue
            bad.append(f"{use!r} ({own}, rank {RANK[own]}, imports {other}, rank {RANK[other]})")
    assert not bad, "imports of a higher or sibling layer:\n" + "\n".join(bad)
    stale = ALLOWED_UPWARD_IMPORTS - allowed_seen
    assert not stale, f"ALLOWED_UPWARD_IMPORTS lists imports that are gone: {sorted(stale)}"


def test_no_module_reads_another_modules_private_names():
    bad, allowed_seen = [], set()
    for module, path, tree in _parsed():
        for use in _private_reads(module, path, tree):
            key = (module, use.what)
            if key in ALLOWED_PRIVATE_READS:
                allowed_seen.add(key)
                continue
            bad.append(repr(use))
    assert not bad, "reads of another module's private names:\n" + "\n".join(bad)
    stale = ALLOWED_PRIVATE_READS - allowed_seen
    assert not stale, f"ALLOWED_PRIVATE_READS lists reads that are gone: {sorted(stale)}"


# ---------------------------------------------------------------- the walk itself
def _check_source(module: str, source: str) -> tuple[list[str], list[str]]:
    """(upward imports, private reads) of ``source`` as if it were ``module``."""
    path = PACKAGE.joinpath(*module.split(".")[1:]).with_suffix(".py")
    tree = ast.parse(source)
    own = _layer(module)
    up = [
        u.target
        for u in _imports(module, path, tree)
        if _layer(u.target) != own and RANK[_layer(u.target)] >= RANK[own]
    ]
    private = [u.what for u in _private_reads(module, path, tree)]
    return up, private


@pytest.mark.parametrize(
    ("source", "upward"),
    [
        ("from ..sim import Simulator", ["wmm.sim"]),
        ("from ..planning import generator", ["wmm.planning.generator"]),
        ("def f():\n    import wmm.viz.live", ["wmm.viz.live"]),
        ("from ..redundancy.problem import wrap_angle", ["wmm.redundancy.problem"]),
        ("from .. import Robot", []),  # the root's lazy name is the model's
        ("from ..model.robot import Robot\nfrom .gains import TaskGains", []),
        ("import numpy as np\nfrom ..task import TASK_DIM", []),
    ],
)
def test_the_walk_sees_upward_imports(source, upward):
    """Seen from wmm.control.x: the sibling and higher layers are caught, lower ones not."""
    assert _check_source("wmm.control.x", source)[0] == upward


@pytest.mark.parametrize(
    ("source", "private"),
    [
        ("from ..scenario.schema import _Ctx", ["wmm.scenario.schema._Ctx"]),
        ("def f(robot):\n    return robot._arm_iv", ["robot._arm_iv"]),
        ("class K:\n    def f(self):\n        return self.robot._full_q", ["self.robot._full_q"]),
        (
            "from ..model import robot\nx = robot._PLATFORM_FRAME",
            ["wmm.model.robot._PLATFORM_FRAME"],
        ),
        ("import sys\nf = sys._getframe", []),  # not a wmm module
        ("class A:\n    def f(self):\n        return self._x", []),
        ("class R:\n    pass\ndef f(r: R):\n    return r._n", []),  # this module's class
        ("class R:\n    pass\ndef f():\n    r = R()\n    return r._n", []),
        ("from .. import __version__", []),
    ],
)
def test_the_walk_sees_private_reads(source, private):
    assert _check_source("wmm.viz.x", source)[1] == private
