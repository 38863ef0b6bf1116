"""summary.json's joint_use against the trajectory and the URDF, read independently: the
recorded rates and torques of trajectory.csv and the <limit> elements of the URDF file."""

from __future__ import annotations

import csv
import json
import xml.etree.ElementTree as ET

import pytest
from helpers import REPO

from wmm.cli import main

FREE = """
name: joint-use
robot: {{urdf: {urdf}}}
start: {{platform: [0.0, 0.0], heading: 0.0, arm: [0.0, 0.5, -1.2]}}
target: {{ee: [2.0, 1.0, 0.6]}}
outputs: {{plots: false}}
"""


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    folder = tmp_path_factory.mktemp("joint-use")
    path = folder / "free.yaml"
    path.write_text(FREE.format(urdf=REPO / "urdf" / "wmm.urdf"))
    out = folder / "r"
    assert main(["run", str(path), "--out", str(out), "-q", "--duration", "1.5"]) in (0, 1)
    return out


def test_peaks_and_ratios_are_the_trajectorys_and_the_urdfs(run):
    summary = json.loads((run / "summary.json").read_text())
    with open(run / "trajectory.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    limits = {
        j.get("name"): j.find("limit")
        for j in ET.parse(REPO / "urdf" / "wmm.urdf").getroot().findall("joint")
    }
    use = summary["joint_use"]
    # Columns of trajectory.csv: v_w_r, v_w_l, v_<arm joint>; the same for tau.
    columns = {"wheel_right_joint": "w_r", "wheel_left_joint": "w_l"}
    assert list(use) == ["wheel_right_joint", "wheel_left_joint", "joint_1", "joint_2", "joint_3"]
    for name, u in use.items():
        col = columns.get(name, name)
        peak_rate = max(abs(float(r[f"v_{col}"])) for r in rows)
        peak_effort = max(abs(float(r[f"tau_{col}"])) for r in rows)
        velocity = float(limits[name].get("velocity"))
        effort = float(limits[name].get("effort"))
        # trajectory.csv holds 9 significant digits
        assert u["peak_rate"] == pytest.approx(peak_rate, rel=1e-8, abs=1e-12)
        assert u["peak_effort"] == pytest.approx(peak_effort, rel=1e-8, abs=1e-12)
        assert u["rate_limit"] == velocity and u["effort_limit"] == effort
        assert u["rate_ratio"] == pytest.approx(peak_rate / velocity, rel=1e-8, abs=1e-12)
        assert u["effort_ratio"] == pytest.approx(peak_effort / effort, rel=1e-8, abs=1e-12)
        assert u["rate_unit"] == "rad/s" and u["effort_unit"] == "N m"
