"""UrdfInfo (yourdfpy's reading of a URDF): shapes with their origins, sizes, meshes and
colours, joint types, and a bad file named in one error."""

from __future__ import annotations

import numpy as np
import pytest

from wmm.errors import ModelError
from wmm.model.urdf_info import UrdfInfo

URDF = """<?xml version="1.0"?>
<robot name="r">
  <material name="blue"><color rgba="0 0 0.8 1"/></material>
  <link name="a">
    <visual>
      <origin xyz="1 2 3" rpy="{r} {p} {y}"/>
      <geometry><box size="0.1 0.2 0.3"/></geometry>
      <material name="blue"/>
    </visual>
    <visual><geometry><mesh filename="meshes/m.stl" scale="2"/></geometry></visual>
    <collision><geometry><cylinder radius="0.05" length="0.4"/></geometry></collision>
    <collision>
      <geometry><mesh filename="package://pkg/m.stl" scale="1 2 3"/></geometry>
    </collision>
  </link>
  <link name="b">
    <visual>
      <geometry><sphere radius="0.2"/></geometry>
      <material name="own"><color rgba="0.1 0.2 0.3 0.4"/></material>
    </visual>
  </link>
  <joint name="j" type="continuous"><parent link="a"/><child link="b"/></joint>
</robot>
"""


def test_shapes_origins_meshes_and_colours(tmp_path):
    r, p, y = 0.3, -0.7, 1.1
    path = tmp_path / "r.urdf"
    path.write_text(URDF.format(r=r, p=p, y=y))
    (tmp_path / "pkg").mkdir()
    info = UrdfInfo.load(path, package_dirs=[str(tmp_path)])
    assert info.name == "r" and info.link_names == ("a", "b")
    assert info.joint_type("j") == "continuous" and info.joint_type("nope") is None
    assert info.child_link("j") == "b"
    box, mesh = info.shapes("a", collision=False)
    c, s = np.cos, np.sin
    Rx = np.array([[1, 0, 0], [0, c(r), -s(r)], [0, s(r), c(r)]])
    Ry = np.array([[c(p), 0, s(p)], [0, 1, 0], [-s(p), 0, c(p)]])
    Rz = np.array([[c(y), -s(y), 0], [s(y), c(y), 0], [0, 0, 1]])
    # URDF's rpy: R = Rz(yaw) Ry(pitch) Rx(roll), about fixed axes
    assert np.allclose(box.origin[:3, :3], Rz @ Ry @ Rx, rtol=0, atol=1e-15)
    assert np.array_equal(box.origin[:3, 3], [1.0, 2.0, 3.0])
    assert box.kind == "box" and box.size == (0.1, 0.2, 0.3)
    assert box.rgba == (0.0, 0.0, 0.8, 1.0)  # the robot-level material of its name
    assert mesh.kind == "mesh" and mesh.size == (2.0, 2.0, 2.0) and mesh.rgba is None
    assert mesh.mesh == str(tmp_path / "meshes" / "m.stl")
    assert np.array_equal(mesh.origin, np.eye(4))
    cylinder, packaged = info.shapes("a", collision=True)
    assert cylinder.kind == "cylinder" and cylinder.size == (0.05, 0.4)
    assert packaged.size == (1.0, 2.0, 3.0)
    assert packaged.mesh == str(tmp_path / "pkg" / "m.stl")
    (sphere,) = info.shapes("b", collision=False)
    assert sphere.size == (0.2,) and sphere.rgba == (0.1, 0.2, 0.3, 0.4)
    assert info.shapes("b", collision=True) == ()
    assert info.inertia_problems() == () and info.validate()
    with pytest.raises(ModelError, match="no link 'c'; links are"):
        info.shapes("c")
    with pytest.raises(ModelError, match="no joint 'k'; joints are"):
        info.child_link("k")


@pytest.mark.parametrize(
    ("text", "words"),
    [
        ("<robot name='r'><link name='a'></robot>", "not valid XML"),
        ("<robot name='r'></robot>", "the URDF has no links"),
        ("<robot name='r'><link/></robot>", "not a valid URDF: 'name'"),
        (
            "<robot name='r'><link name='a'><collision><geometry><cone/></geometry>"
            "</collision></link></robot>",
            "Unknown tag: cone",
        ),
        (
            "<robot name='r'><link name='a'><inertial><mass value='x'/></inertial></link></robot>",
            "not a valid URDF: could not convert string to float: 'x'",
        ),
    ],
)
def test_a_bad_urdf_names_the_file(tmp_path, text, words):
    path = tmp_path / "bad.urdf"
    path.write_text(text)
    with pytest.raises(ModelError, match=words) as info:
        UrdfInfo.load(path)
    assert str(path) in str(info.value)


def test_a_missing_file_or_a_folder_is_named(tmp_path):
    with pytest.raises(ModelError, match="URDF file not found"):
        UrdfInfo.load(tmp_path / "none.urdf")
    with pytest.raises(ModelError, match="is a folder, not a URDF file"):
        UrdfInfo.load(tmp_path)
