"""wmm.check and wmm.collision.self_collision: a robot's checks before it runs."""

from __future__ import annotations

import numpy as np
import pytest

import wmm
from wmm.check import check_robot
from wmm.collision.self_collision import SelfCollision
from wmm.model.compose import compose
from wmm.resources import example_robot_data_share

PANDA = "example-robot-data:panda_description/urdf/panda.urdf"


def test_the_paper_robot_passes_every_check(paper_robot):
    report = check_robot(paper_robot)
    assert report.status == "pass", report.text()
    names = {c.name for c in report.checks}
    assert {"task Jacobian", "Eq. (5)", "passivity", "self-collision (neutral)"} <= names
    assert report.facts["total_mass_kg"] == pytest.approx(73.8, abs=0.05)


def test_a_wrong_jacobian_fails(paper_robot, monkeypatch):
    """The Jacobian check compares against the kinematics: a Jacobian off by 1 % fails it."""
    true = type(paper_robot).task_jacobian
    monkeypatch.setattr(type(paper_robot), "task_jacobian", lambda self, q: 1.01 * true(self, q))
    report = check_robot(paper_robot)
    jac = next(c for c in report.checks if c.name == "task Jacobian")
    assert jac.status == "fail" and report.status == "fail"


@pytest.fixture(scope="module")
def panda_on_paper(tmp_path_factory, repo):
    out = tmp_path_factory.mktemp("panda") / "panda_on_wmm.urdf"
    compose(
        repo / "urdf" / "wmm.urdf",
        PANDA,
        out,
        parent_link="base_link",
        xyz=(0.1, 0, 0.25),
        drop=("link_1",),
        prefix="",
    )
    return wmm.Robot.from_urdf(out)


def test_self_collision_finds_the_pandas_folded_wrist(panda_on_paper):
    """At its zero posture the Panda's link 5 passes through link 7 and the hand (the
    collision meshes of example-robot-data); adjacent links are not pairs."""
    sc = SelfCollision(panda_on_paper)
    q = panda_on_paper.neutral_configuration()
    pairs = {(c.link_a, c.link_b) for c in sc.contacts(q)}
    assert ("panda_link5", "panda_link7") in pairs
    assert ("panda_link5", "panda_link6") not in sc.pairs  # adjacent: never checked
    # Folded out (the Panda's SRDF "ready" posture), nothing touches but the fingers.
    ready = q.copy()
    ready[3:10] = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]
    touching = {(c.link_a, c.link_b) for c in sc.contacts(ready)}
    assert touching <= {("panda_leftfinger", "panda_rightfinger")}
    assert sc.closest(ready).distance <= 1e-9


def test_the_srdf_disables_its_pairs(panda_on_paper):
    srdf = (
        example_robot_data_share() / "example-robot-data/robots/panda_description/srdf/panda.srdf"
    )
    plain = SelfCollision(panda_on_paper)
    with_srdf = SelfCollision(panda_on_paper, srdf)
    assert len(with_srdf.pairs) < len(plain.pairs)
    q = panda_on_paper.neutral_configuration()
    assert ("panda_leftfinger", "panda_rightfinger") not in {
        (c.link_a, c.link_b) for c in with_srdf.contacts(q)
    }
    report = check_robot(panda_on_paper, srdf)
    assert any(
        c.name.startswith("self-collision (") and c.name != "self-collision (neutral)"
        for c in report.checks
    )  # the SRDF's named postures are checked too


def test_self_distance_is_positive_when_apart(paper_robot, rng):
    sc = SelfCollision(paper_robot)
    q = paper_robot.neutral_configuration()
    closest = sc.closest(q)
    assert closest is not None and closest.distance > 0.1
    assert sc.contacts(q) == []
    assert np.isfinite(closest.distance)


# ------------------------------------------------------------------------ wmm check
def test_wmm_check_exit_codes(repo, panda_on_paper, capsys):
    """0 when every check passes (the paper's robot), 1 when one warns (the Panda at its
    folded zero posture), 2 for a base that is not a differential drive (TIAGo Pro)."""
    from wmm.cli import main

    assert main(["check", str(repo / "urdf" / "wmm.urdf")]) == 0
    assert "=> pass" in capsys.readouterr().out
    assert main(["check", str(panda_on_paper.urdf.path), "--json"]) == 1
    import json

    data = json.loads(capsys.readouterr().out)
    assert data["status"] == "warn"
    assert main(["check", "example-robot-data:tiago_pro_description/robots/tiago_pro.urdf"]) == 2
    assert "not a differential drive" in capsys.readouterr().err
    assert main(["check", str(repo / "urdf" / "wmm.urdf"), "--srdf", "/nonexistent.srdf"]) == 2
