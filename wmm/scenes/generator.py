r"""Seeded random scenes: scenario mappings for the paper's robot or TIAGo, each with a route.

:func:`generate` makes ``count`` scenario mappings (what a scenario YAML file
holds, docs/scenarios.md). Scene ``i`` of seed ``S`` draws from its own
``numpy.random.Generator`` of ``SeedSequence([S, i])``, so it is the same
whatever ``count`` is and whatever the other scenes are.

A scene: the platform starts at a random place and heading, the end-effector
target is 15 to 25 m away (``distance``) at a height drawn across the arm's
reach (``heights``); between them a layout of :mod:`wmm.scenes.layouts`
(``field``, ``wall``, ``trap``, ``corridor``, in turn), obstacles kept
``clear_radius`` away from the start and the target. Each candidate is
**checked** as a run would check it (:func:`~wmm.scenario.check_scenario`:
the start clear of obstacles, the target reachable, the GA's placement at it)
and must have a route for the platform from its start to that placement
(:class:`~wmm.planning.route.RoutePlanner`); a candidate that fails is drawn
again (at most ``max_attempts`` times). The scene's ``description`` carries
the generator's parameters, the attempt, and the route's length and
narrowest clearance.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, cast

import numpy as np

from ..errors import ModelError, PlanningError, ScenarioError, WmmError
from ..logrelay import captured, replay
from ..model.robot import Robot
from ..planning.route import (
    RouteParams,
    RoutePlanner,
    cross_sections,
    platform_footprint,
    signed_distance,
)
from ..resources import paper_urdf, resolve_robot_path
from ..scenario import check_scenario, parse_scenario
from .layouts import KINDS, layout

if TYPE_CHECKING:
    from ..redundancy import RedundancyResult

__all__ = ["ROBOTS", "GeneratorError", "RobotPreset", "SceneParams", "generate"]

#: Version of the generator's drawing: bumped when the same seed would give other scenes.
GENERATOR_VERSION = 1


class GeneratorError(WmmError):
    """The scene generator got bad parameters, or could not make a valid scene."""


@dataclass(frozen=True)
class RobotPreset:
    """The scenario sections that make a robot's generated scenes.

    Attributes:
        robot: the ``robot:`` section.
        start_arm: the start posture (``start.arm``).
        heights: ``(low, high)`` [m] of the end-effector targets.
        sections: other sections (``ga``, ``planner``, ``potential``) as in the
            robot's shipped scenario.
    """

    robot: dict
    start_arm: tuple[float, ...]
    heights: tuple[float, float]
    sections: dict = field(default_factory=dict)


def _paper() -> RobotPreset:
    # scenarios/cluttered.yaml's start posture; heights across the reach the GA accepts
    # (manipulability >= 0.08 with the joints 0.1 rad inside their limits).
    return RobotPreset({"urdf": str(paper_urdf())}, (0.0, 0.3, -1.2), (0.2, 1.2))


def _tiago() -> RobotPreset:
    # As scenarios/tiago.yaml.
    return RobotPreset(
        {
            "urdf": "example-robot-data:tiago_description/robots/tiago_no_hand.urdf",
            "wheels": ["wheel_right_joint", "wheel_left_joint"],
            "ee_frame": "arm_tool_link",
        },
        (0.15, 1.37, -0.24, -0.98, 0.98, 0.0, 0.0, 0.0, 0.0, -0.13),
        (0.4, 1.3),
        {
            "ga": {"manipulability_threshold": 0.1, "placement_radius": 1.0},
            "planner": {"ga_trigger": 0.06},
        },
    )


#: Robot presets by name.
ROBOTS = {"paper": _paper, "tiago": _tiago}


@dataclass(frozen=True)
class SceneParams:
    """What the generator draws from.

    Attributes:
        distance: ``(low, high)`` [m] from the platform's start to the target.
        density: ``(low, high)`` [1/m^2] of the scattered obstacles (sparse to dense).
        kinds: the layouts, used in turn (scene ``i`` gets ``kinds[i % len(kinds)]``).
        clear_radius: [m] no obstacle within this (horizontal) distance of the
            start's platform point or of the target.
        duration: [s] ``simulation.duration`` of the scenes: the way at the
            speed limit (0.4 m/s) takes 40-65 s, detours more.
        max_attempts: [-] candidates drawn per scene before giving up.
    """

    distance: tuple[float, float] = (15.0, 25.0)
    density: tuple[float, float] = (0.01, 0.08)
    kinds: tuple[str, ...] = KINDS
    clear_radius: float = 2.0
    duration: float = 150.0
    max_attempts: int = 20

    def __post_init__(self) -> None:
        for name in ("distance", "density"):
            lo, hi = getattr(self, name)
            if not (0.0 <= lo <= hi and math.isfinite(hi)):
                raise GeneratorError(
                    f"SceneParams.{name} must be (low, high) with 0 <= low <= high, got {(lo, hi)}"
                )
        bad = [k for k in self.kinds if k not in KINDS]
        if bad or not self.kinds:
            raise GeneratorError(
                f"SceneParams.kinds: unknown {bad}; layouts are: {', '.join(KINDS)}"
            )
        if not self.max_attempts >= 1:
            raise GeneratorError(f"SceneParams.max_attempts must be >= 1, got {self.max_attempts}")


def _transform(obstacles: list[dict], origin: np.ndarray, angle: float) -> list[dict]:
    """The obstacles turned by ``angle`` about the origin and moved to ``origin`` (world)."""
    c, s = math.cos(angle), math.sin(angle)

    def xy(x, y):
        return [round(origin[0] + c * x - s * y, 3), round(origin[1] + s * x + c * y, 3)]

    out = []
    for o in obstacles:
        o = dict(o)
        if o["type"] == "cylinder":
            o["x"], o["y"] = xy(o["x"], o["y"])
        else:
            o["center"] = [*xy(*o["center"][:2]), o["center"][2]]
            if o["type"] == "box":
                o["yaw"] = round(math.remainder(o["yaw"] + angle, 2 * math.pi), 3)
        out.append(o)
    return out


def _horizontal_clear(o: dict, p: np.ndarray, radius: float) -> bool:
    """The obstacle's horizontal shadow keeps ``radius`` [m] from the point ``p`` (2,)."""
    obstacle = parse_scenario(
        {
            "robot": {"urdf": str(paper_urdf())},
            "obstacles": [o],
            "start": _PROBE,
            "target": _PROBE_T,
        }
    ).obstacles[0]
    sections = cross_sections([obstacle], -1e9, 1e9)
    return all(signed_distance(s, np.asarray(p)[None, :2])[0] > radius for s in sections)


_PROBE = {"platform": [0.0, 0.0], "arm": [0.0, 0.0, 0.0]}
_PROBE_T = {"ee": [0.0, 0.0, 0.5]}


def _candidate(
    rng, index: int, seed: int, robot: str, preset: RobotPreset, params: SceneParams, width: float
):
    kind = params.kinds[index % len(params.kinds)]
    distance = float(rng.uniform(*params.distance))
    density = float(rng.uniform(*params.density))
    height = float(rng.uniform(*preset.heights))
    origin = np.round(rng.uniform(-10.0, 10.0, 2), 3)
    angle = float(rng.uniform(-math.pi, math.pi))
    heading_offset = float(rng.uniform(-math.pi / 2, math.pi / 2))
    local, extra = layout(kind, rng, distance, width, density)
    obstacles = _transform(local, origin, angle)
    target = origin + distance * np.array([math.cos(angle), math.sin(angle)])
    obstacles = [
        o
        for o in obstacles
        if _horizontal_clear(o, origin, params.clear_radius)
        and _horizontal_clear(o, target, params.clear_radius)
    ]
    drawn = {
        "kind": kind,
        "distance": round(distance, 3),
        "density": round(density, 4),
        "ee_height": round(height, 3),
        "angle": round(angle, 4),
        **extra,
    }
    scene: dict[str, Any] = {
        "name": f"scene_{robot}_{seed}_{index:03d}",
        "robot": dict(preset.robot),
        "obstacles": obstacles,
        "start": {
            "platform": [float(origin[0]), float(origin[1])],
            "heading": round(math.remainder(angle + heading_offset, 2 * math.pi), 4),
            "arm": list(preset.start_arm),
        },
        "target": {
            "ee": [round(float(target[0]), 3), round(float(target[1]), 3), round(height, 3)]
        },
        **{k: dict(v) for k, v in preset.sections.items()},
        "simulation": {"duration": params.duration},
    }
    return _plain(scene), _plain(drawn)


def _plain(x):
    """Python numbers, lists and dicts only (what YAML writes and reads back the same)."""
    if isinstance(x, dict):
        return {k: _plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple, np.ndarray)):
        return [_plain(v) for v in x]
    if isinstance(x, (bool, np.bool_)):
        return bool(x)
    if isinstance(x, (int, np.integer)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        return float(x)
    return x


def generate(
    count: int,
    seed: int,
    robot: str = "paper",
    params: SceneParams | None = None,
    start_index: int = 0,
    workers: int = 1,
) -> list[dict]:
    """``count`` checked scenario mappings (module docstring).

    Args:
        count: how many scenes.
        seed: the seed; scene ``i`` uses ``SeedSequence([seed, i])``.
        robot: ``"paper"`` (urdf/wmm.urdf) or ``"tiago"`` (example-robot-data).
        params: what to draw from.
        start_index: index of the first scene (``generate(n, s, start_index=k)``
            gives scenes ``k .. k + n - 1`` of seed ``s``).
        workers: generate on this many processes (each scene checks a GA placement and
            a route, about 1-2 s); the scenes are the same for any count, as scene ``i``
            draws from its own stream.

    Raises:
        GeneratorError: bad arguments, or no valid candidate within ``max_attempts``.
    """
    if not (isinstance(count, int) and count >= 0):
        raise GeneratorError(f"count must be an integer >= 0, got {count!r}")
    if not (isinstance(seed, int) and seed >= 0):
        raise GeneratorError(f"seed must be an integer >= 0, got {seed!r}")
    if robot not in ROBOTS:
        raise GeneratorError(f"unknown robot {robot!r}; robots are: {', '.join(ROBOTS)}")
    params = params or SceneParams()
    if not (isinstance(workers, int) and workers >= 1):
        raise GeneratorError(f"workers must be an integer >= 1, got {workers!r}")
    if workers > 1 and count > 1:
        return _generate_parallel(count, seed, robot, params, start_index, workers)
    preset = ROBOTS[robot]()
    out = []
    spec = preset.robot
    try:
        model = Robot.from_urdf(
            resolve_robot_path(spec["urdf"]),
            wheels=spec.get("wheels"),
            ee_frame=spec.get("ee_frame"),
        )
    except ModelError as exc:  # pragma: no cover - the presets load on every supported install
        raise GeneratorError(f"robot {robot!r}: {exc}") from exc
    width = platform_footprint(model).width
    for index in range(start_index, start_index + count):
        rng = np.random.default_rng(np.random.SeedSequence([seed, index]))
        failures = []
        for attempt in range(params.max_attempts):
            scene, drawn = _candidate(rng, index, seed, robot, preset, params, width)
            try:
                sc = parse_scenario(scene)
                b, ga = check_scenario(sc)
                # a generated scene gives no target.platform: the GA's placement is there
                placement = cast("RedundancyResult", ga)
                rp = RoutePlanner(b.robot, b.scene, RouteParams(preferred=sc.potential.rho_0))
                route = rp.plan(b.q0[:2], placement.q_ga)
            except (ScenarioError, PlanningError) as exc:
                failures.append(f"attempt {attempt}: {exc}")
                continue
            details = ", ".join(f"{k}={v}" for k, v in drawn.items())
            scene["description"] = (
                f"Generated by wmm.scenes (generator {GENERATOR_VERSION}): robot={robot}, seed={seed}, "
                f"index={index}, attempt={attempt}, {details}, obstacles={len(scene['obstacles'])}; "
                f"route {route.length:.2f} m, narrowest route clearance {route.min_clearance:.3f} m."
            )
            out.append(_ordered(scene))
            break
        else:
            raise GeneratorError(
                f"scene {index} of seed {seed}: no valid candidate in {params.max_attempts} attempts; "
                f"last: {failures[-1] if failures else '?'}"
            )
    return out


def _generate_parallel(
    count: int, seed: int, robot: str, params: SceneParams, start_index: int, workers: int
) -> list[dict]:
    """:func:`generate` over ``workers`` processes, one scene per task, in index order."""
    from concurrent.futures import ProcessPoolExecutor

    indices = range(start_index, start_index + count)
    out = []
    with ProcessPoolExecutor(max_workers=min(workers, count)) as pool:
        parts = pool.map(
            _generate_logged,
            [1] * count,
            [seed] * count,
            [robot] * count,
            [params] * count,
            indices,
        )
        for part, log in parts:
            replay(log)  # each worker's warnings, once (wmm.logrelay)
            out.extend(part)
    return out


def _generate_logged(*args) -> tuple[list[dict], list]:
    """:func:`generate` in a worker: its scenes and what it logged (:mod:`wmm.logrelay`)."""
    with captured() as log:
        return generate(*args), log


_ORDER = (
    "name",
    "description",
    "robot",
    "obstacles",
    "start",
    "target",
    "potential",
    "planner",
    "ga",
    "simulation",
)


def _ordered(scene: dict) -> dict:
    return {k: scene[k] for k in _ORDER if k in scene}
