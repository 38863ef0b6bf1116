"""The route guide's passage bound (docs/planning.md, "Passages"): where the route is narrow,
the end-effector's subgoal comes in line with the platform so that it fits where the
platform fits; in open space the GA's offset is used as it is."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wmm.collision import Box, RobotGeometry, Scene
from wmm.params import PlannerParams, PotentialParams
from wmm.planning import PathGenerator, PotentialField
from wmm.planning.route import RoutePlanner

DOOR_X = 7.0


def _room_with_door(door: float) -> list[Box]:
    """A 6 x 6 m room round (10, 0) entered through a door of width ``door`` at x = 7."""
    t, half = 0.3, 3.0
    part = (2 * half - door) / 2
    return [
        Box((DOOR_X, door / 2 + part / 2, 1.0), (t, part, 2.0)),
        Box((DOOR_X, -door / 2 - part / 2, 1.0), (t, part, 2.0)),
        Box((13.0, 0.0, 1.0), (t, 2 * half + t, 2.0)),
        Box((10.0, half, 1.0), (2 * half + t, t, 2.0)),
        Box((10.0, -half, 1.0), (2 * half + t, t, 2.0)),
    ]


def _box_distance_2d(p: np.ndarray, box: Box) -> float:
    """[m] distance in the plane from the point ``p`` to an axis-aligned box's footprint."""
    c, h = np.asarray(box.center[:2]), 0.5 * np.asarray(box.size[:2])
    return float(np.linalg.norm(np.maximum(np.abs(p - c) - h, 0.0)))


@pytest.fixture(scope="module")
def door_planner(paper_robot):
    door = 0.65 + 0.3  # the paper's platform's width (its wheels' outer faces) + 0.3 m
    obstacles = _room_with_door(door)
    scene = Scene(obstacles)
    route = RoutePlanner(paper_robot, scene).plan([0.0, 0.5], [10.0, 0.0])
    assert abs(route.width - 0.65) < 1e-9
    field = PotentialField(paper_robot, scene, RobotGeometry(paper_robot), PotentialParams())
    goal = np.array([10.5, 0.0, 0.8, 10.0, 0.0])
    X_start = np.array([0.0, 1.3, 0.8, 0.0, 0.5])
    # The arm beside the platform: the end-effector 0.8 m to the platform's left.
    planner = PathGenerator(
        field, goal, X_start, 0.0, PlannerParams(), ga_offset=np.array([0.0, -0.8]), route=route
    )
    return planner, route, obstacles


def test_the_subgoal_keeps_the_ga_offset_in_open_space(door_planner):
    planner, route, _ = door_planner
    Z_p = np.concatenate([[0.0, 1.3, 0.8], route.at(0.0).point])
    planner._s = 0.0
    sub, rho_0 = planner._follow(0.0, Z_p)
    assert rho_0 == PotentialParams().rho_0  # open: the field's own influence distance
    delta = planner._from_route_frame(planner._delta_local, route.at(planner.params.lookahead).s)
    # Exactly the route's point less the offset (nothing is bounded in open space).
    assert np.array_equal(sub[:2], sub[3:] - delta)
    assert np.array_equal(
        planner.temporary_offset(Z_p), planner._from_route_frame(planner._delta_local, planner._s)
    )


def test_in_the_door_the_end_effector_subgoal_fits_where_the_platform_fits(door_planner):
    planner, route, obstacles = door_planner
    margin = planner.params.passage_margin
    length = math.hypot(*planner._delta_local)
    bounded = 0
    for s in np.arange(0.0, route.length - planner.params.lookahead, 0.1):
        p = route.at(s).point
        Z_p = np.concatenate([[p[0], p[1] + 0.8, 0.8], p])
        planner._s = max(s - 0.5, 0.0)
        sub, rho_0 = planner._follow(0.0, Z_p)
        ee, platform = sub[:2], sub[3:]
        # The offset's length is kept: the arm's reach does not change.
        assert abs(np.linalg.norm(platform - ee) - length) < 1e-9
        if rho_0 < PotentialParams().rho_0:  # a narrow part of the route is in the window
            bounded += 1
            # The end-effector's subgoal is outside every wall's influence zone, by the margin.
            clear = min(_box_distance_2d(ee, b) for b in obstacles)
            assert clear >= rho_0 + margin - 0.01, (s, clear, rho_0)  # 0.01: the route's cells
            # and the temporary target of Eq. (13) uses the same offset.
            np.testing.assert_allclose(
                planner.temporary_offset(Z_p),
                planner._from_route_frame(planner._offset_local(), planner._s),
            )
    assert bounded >= 10


def test_the_bound_turns_the_offset_the_short_way_and_keeps_its_side(door_planner):
    planner, _, _ = door_planner
    saved = planner._delta_local, planner._lateral_max
    try:
        planner._lateral_max = 0.2
        for d, along_sign in (((-0.3, 0.7), -1), ((0.3, -0.7), 1), ((0.0, 0.7), -1)):
            planner._delta_local = np.array(d)
            out = planner._offset_local()
            assert abs(out[1]) == pytest.approx(0.2) and np.sign(out[1]) == np.sign(d[1])
            assert np.sign(out[0]) == along_sign
            assert np.linalg.norm(out) == pytest.approx(np.linalg.norm(d))
        planner._delta_local = np.array([0.5, 0.1])  # within the bound: the same array
        assert planner._offset_local() is planner._delta_local
    finally:
        planner._delta_local, planner._lateral_max = saved


def test_at_the_narrowest_door_the_slack_keeps_half_the_free_margin(door_planner):
    """A fixed 0.1 m of slack at a door whose route clearance is less than 0.1 m above the
    required left an influence zone a few centimetres deep, and a platform that drifted
    into it was held by a repulsion of ~800 J/m (generated scene 109 of seed 20261216):
    the slack is at most half the clearance above the required."""
    planner, route, _ = door_planner
    slack, c_min = planner.params.passage_slack, float(route.clearance.min())
    assert 0.0 < c_min - route.required < 2.0 * slack  # a door where the full slack would act
    seen = []
    for s in np.arange(0.0, route.length - planner.params.lookahead, 0.1):
        p = route.at(s).point
        planner._s = max(s - 0.5, 0.0)
        seen.append(planner._follow(0.0, np.concatenate([[p[0], p[1] + 0.8, 0.8], p]))[1])
    narrowest = min(seen)
    # Half the margin between the required clearance and the door's clearance on each side.
    assert narrowest - route.required == pytest.approx(0.5 * (c_min - route.required), abs=1e-12)
    assert narrowest > c_min - slack  # deeper than the full slack would leave
    # Where the route is wide the slack is the full passage_slack (or rho_0 is the field's).
    wide = [r for r in seen if r > c_min + slack]
    assert wide and all(r <= PotentialParams().rho_0 for r in wide)
