"""scenario.build.reach_envelope: the sampled reach, the same as Robot.ee_position row by row."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wmm.scenario import reach_envelope


def _by_hand(robot, samples, seed):
    rng = np.random.default_rng(seed)
    q = robot.neutral_configuration()
    z, r = [], []
    for _ in range(samples):
        q[3:] = rng.uniform(robot.arm_lower, robot.arm_upper)
        p = robot.ee_position(q)
        z.append(p[2])
        r.append(math.hypot(p[0], p[1]))
    return min(z), max(z), max(r)


@pytest.mark.parametrize("seed", [0, 5])
def test_the_envelope_is_ee_position_over_the_same_draws(any_robot, seed):
    got = reach_envelope(any_robot, samples=300, seed=seed)
    assert (got.z_min, got.z_max, got.horizontal) == _by_hand(any_robot, 300, seed)
