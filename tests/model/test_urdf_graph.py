"""A URDF's joints must form one tree: a loop, a link with two parents, links no joint
connects, refused naming the joint and the links before Pinocchio's parser (which walks
the joints without a visited set) sees the file."""

from __future__ import annotations

import subprocess
import sys

import networkx as nx
import pytest
from helpers import REPO, free_scenario_text
from hypothesis import given, settings
from hypothesis import strategies as st

from wmm.errors import ModelError
from wmm.model.urdf_check import check_urdf_file


def _urdf(links: list[str], joints: list[tuple[str, str, str]]) -> str:
    body = "".join(f'<link name="{n}"/>' for n in links)
    body += "".join(
        f'<joint name="{j}" type="fixed"><parent link="{p}"/><child link="{c}"/></joint>'
        for j, p, c in joints
    )
    return f'<?xml version="1.0"?>\n<robot name="graph">{body}</robot>\n'


CASES = {
    "second-parent": (
        ["base", "a", "b"],
        [("j1", "base", "a"), ("j2", "a", "b"), ("loop", "b", "a")],
        "joint 'loop' makes link 'a' a child twice (of 'base' through 'j1' and of 'b' through "
        "'loop')",
    ),
    "loop-apart": (
        ["base", "a", "b", "c"],
        [("j1", "base", "a"), ("j2", "b", "c"), ("j3", "c", "b")],
        "the joints form a loop: b -> c -> b (joints 'j2', 'j3')",
    ),
    "root-is-a-child": (
        ["base", "a", "b"],
        [("j1", "base", "a"), ("j2", "a", "b"), ("back", "b", "base")],
        "the joints form a loop: base -> a -> b -> base (joints 'j1', 'j2', 'back')",
    ),
    "two-roots": (
        ["base", "a", "b", "c"],
        [("j1", "base", "a"), ("j2", "b", "c")],
        "2 links are the child of no joint ('base', 'b')",
    ),
    "itself": (
        ["base", "a"],
        [("j1", "base", "a"), ("self", "a", "a")],
        "joint 'self' joins link 'a' to itself",
    ),
    "joint-twice": (
        ["base", "a", "b"],
        [("j1", "base", "a"), ("j1", "base", "b")],
        "joint 'j1' is defined more than once",
    ),
}


@pytest.mark.parametrize("case", list(CASES), ids=list(CASES))
def test_a_graph_that_is_not_a_tree_is_named(tmp_path, case):
    links, joints, words = CASES[case]
    path = tmp_path / "g.urdf"
    path.write_text(_urdf(links, joints))
    with pytest.raises(ModelError) as info:
        check_urdf_file(path)
    assert words in str(info.value) and str(path) in str(info.value)


def test_a_tree_passes_and_so_does_the_shipped_robot(tmp_path):
    path = tmp_path / "tree.urdf"
    path.write_text(
        _urdf(["base", "a", "b", "c"], [("j1", "base", "a"), ("j2", "a", "b"), ("j3", "a", "c")])
    )
    check_urdf_file(path)
    check_urdf_file(REPO / "urdf" / "wmm.urdf")
    one = tmp_path / "one.urdf"
    one.write_text(_urdf(["base"], []))
    check_urdf_file(one)


def test_a_long_chain_is_walked_without_recursion(tmp_path):
    """20,000 links in one chain (Python's recursion stops at 1,000): no recursion, and a
    loop closed at its far end is still found, named in a bounded message."""
    n = 20_000
    links = [f"l{i}" for i in range(n)]
    joints = [(f"j{i}", f"l{i}", f"l{i + 1}") for i in range(n - 1)]
    path = tmp_path / "chain.urdf"
    path.write_text(_urdf(links, joints))
    check_urdf_file(path)
    path.write_text(_urdf(links, [*joints, ("back", f"l{n - 1}", "l0")]))
    with pytest.raises(ModelError, match="the joints form a loop: l0 -> l1 -> l2 -> ") as info:
        check_urdf_file(path)
    assert f"({n - 5} more) -> l{n - 1} -> l0" in str(info.value) and len(str(info.value)) < 500


@settings(max_examples=150, deadline=None)
@given(
    st.integers(min_value=1, max_value=7).flatmap(
        lambda n: st.tuples(
            st.just(n),
            st.lists(
                st.tuples(st.integers(0, n - 1), st.integers(0, n - 1)), min_size=0, max_size=9
            ),
        )
    )
)
def test_refused_exactly_when_the_joints_are_not_one_tree(tmp_path_factory, graph):
    """The oracle is networkx's arborescence test (one root, every other link exactly one
    parent, no cycle) on the directed graph parent -> child."""
    n, edges = graph
    links = [f"n{i}" for i in range(n)]
    joints = [(f"j{k}", links[p], links[c]) for k, (p, c) in enumerate(edges)]
    g = nx.MultiDiGraph()
    g.add_nodes_from(links)
    g.add_edges_from((links[p], links[c]) for p, c in edges)
    path = tmp_path_factory.mktemp("g") / "g.urdf"
    path.write_text(_urdf(links, joints))
    is_tree = nx.is_arborescence(g) if n > 1 else not edges
    if is_tree:
        check_urdf_file(path)
    else:
        with pytest.raises(ModelError, match="joint|links are the child of no joint"):
            check_urdf_file(path)


def _wmm(*args, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "wmm", *map(str, args)],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=cwd,
    )


@pytest.mark.parametrize("case", ["second-parent", "root-is-a-child", "two-roots"])
def test_wmm_info_refuses_with_one_line_exit_2(tmp_path, case):
    links, joints, words = CASES[case]
    path = tmp_path / "g.urdf"
    path.write_text(_urdf(links, joints))
    proc = _wmm("info", path)
    assert proc.returncode == 2, proc
    assert proc.stderr.count("\n") == 1 and words in proc.stderr, proc.stderr


def _paper_robot_with(extra_joint: str) -> str:
    """urdf/wmm.urdf with one more joint (the loop that took Pinocchio's parser down: a
    fixed joint from link_3 back to link_2)."""
    text = (REPO / "urdf" / "wmm.urdf").read_text()
    return text.replace("</robot>", extra_joint + "\n</robot>")


def test_validate_and_run_refuse_a_loop_in_the_paper_robot_exit_2(tmp_path):
    urdf = tmp_path / "loop.urdf"
    urdf.write_text(
        _paper_robot_with(
            '<joint name="loop" type="fixed"><parent link="link_3"/><child link="link_2"/></joint>'
        )
    )
    scenario = tmp_path / "loop.yaml"
    scenario.write_text(free_scenario_text(urdf))
    words = "joint 'loop' makes link 'link_2' a child twice"
    for args in (("validate", scenario), ("run", scenario, "--out", tmp_path / "out")):
        proc = _wmm(*args)
        assert proc.returncode == 2, proc
        assert words in proc.stderr and f"{scenario}:2: robot.urdf" in proc.stderr, proc.stderr
    assert not (tmp_path / "out").exists()
