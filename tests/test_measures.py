"""Singularity measures on matrices with known singular values."""

from __future__ import annotations

import numpy as np
import pytest

from wmm.errors import ConfigurationError
from wmm.model import (
    condition_number,
    determinant,
    is_near_singular,
    manipulability,
    singularity_measures,
    smallest_singular_value,
)


def _with_singular_values(rng, sigmas, n):
    m = len(sigmas)
    U, _ = np.linalg.qr(rng.normal(size=(m, m)))
    V, _ = np.linalg.qr(rng.normal(size=(n, n)))
    S = np.zeros((m, n))
    S[:m, :m] = np.diag(sigmas)
    return U @ S @ V.T


def test_measures_of_known_matrices(rng):
    J = _with_singular_values(rng, [3.0, 2.0, 0.5], 5)
    assert manipulability(J) == pytest.approx(3.0, rel=1e-12)
    assert smallest_singular_value(J) == pytest.approx(0.5, rel=1e-12)
    assert condition_number(J) == pytest.approx(6.0, rel=1e-12)
    assert np.isnan(singularity_measures(J).det)
    with pytest.raises(ConfigurationError, match="square"):
        determinant(J)
    Js = _with_singular_values(rng, [2.0, 1.0, 0.25], 3)
    assert abs(determinant(Js)) == pytest.approx(0.5, rel=1e-12)
    assert manipulability(Js) == pytest.approx(np.sqrt(np.linalg.det(Js @ Js.T)), rel=1e-10)


def test_rank_deficient_and_tall():
    J = np.array([[1.0, 0.0], [0.0, 0.0]])
    assert manipulability(J) == 0.0
    assert condition_number(J) == float("inf")
    assert smallest_singular_value(np.ones((3, 2))) == 0.0  # more rows than columns


def test_near_singular_predicate(rng):
    J = _with_singular_values(rng, [1.0, 0.5, 0.01], 3)
    assert is_near_singular(J, 0.02)
    assert not is_near_singular(J, 0.005)
    assert is_near_singular(J, 0.006, measure="manipulability")  # w = 0.005
    assert not is_near_singular(J, 0.004, measure="manipulability")
    assert is_near_singular(J, 0.02, measure="inverse_condition")
    with pytest.raises(ConfigurationError, match="unknown measure 'det'; choose one of sigma_min"):
        is_near_singular(J, 0.1, measure="det")
    with pytest.raises(ConfigurationError, match="margin must be finite and > 0"):
        is_near_singular(J, 0.0)


def test_paper_robot_measures_vanish_on_singular_set(paper_robot):
    from wmm.model import robot_measures

    stretched = np.array([0.0, 0.0, 0.0, 0.0, 0.2, 0.0])
    bent = np.array([0.0, 0.0, 0.0, 0.0, 0.2, -1.2])
    m_s, m_b = robot_measures(paper_robot, stretched), robot_measures(paper_robot, bent)
    assert m_s.task.sigma_min < 1e-12 and m_s.arm.manipulability < 1e-12
    assert m_b.task.sigma_min > 1e-3 and m_b.arm.manipulability > 1e-2
