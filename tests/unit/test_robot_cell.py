"""Robot cells (robot/cell.py): the built-in cell, composed cells of public arms, and one clear
line for each kind of bad cell. Truths: the URDF's own geometry read independently, pybullet's
forward kinematics, pybullet_data's arm URDFs (which ssk did not write)."""

from __future__ import annotations

import math
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from ssk_cli.errors import InputError
from ssk_cli.robot import cell as C
from ssk_cli.robot import ik

ROOT = Path(__file__).resolve().parents[2]
CELLS = ROOT / "assets" / "robots" / "cells"
ARMS = [CELLS / "panda_cart.toml", CELLS / "xarm6_cart.toml"]


@pytest.fixture(autouse=True)
def _cache(tmp_path, monkeypatch):
    monkeypatch.setenv("SSK_CACHE", str(tmp_path / "cache"))


def test_builtin_cell_footprint_is_the_base_box_half_diagonal():
    cell = C.resolve(None)
    root = ET.parse(str(cell.urdf)).getroot()
    box = [link for link in root.findall("link") if link.get("name") == "base_link"][0].find("collision/geometry/box")
    length, width, _ = (float(v) for v in box.get("size").split())
    assert cell.builtin and cell.record() == C.BUILTIN_NAME
    assert cell.footprint_radius == pytest.approx(0.5 * math.hypot(length, width), abs=1e-9)
    assert cell.dof == 7 and cell.base_joints == C.HOLONOMIC_JOINTS
    from ssk_cli.robot.reach import base_radius

    assert base_radius(0.05) == pytest.approx(0.5 * math.hypot(length, width) + 0.05)


@pytest.mark.parametrize("path,dof", [(ARMS[0], 7), (ARMS[1], 6)])
def test_composed_cells_match_pybullet_fk(path, dof):
    pytest.importorskip("pybullet_data", reason="the public arm URDFs ship with pybullet (pybullet_data)")
    import pybullet as p

    from ssk_cli.robot import model

    cell = C.resolve(path)
    chain = ik.arm_chain(str(path))
    assert cell.dof == chain.dof == dof
    client = p.connect(p.DIRECT)
    try:
        handle = model.load_robot(client, urdf=str(path))
        assert handle.joint_names == cell.arm_joints
        rng = np.random.default_rng(0)
        for _ in range(10):
            q = chain.lower + (chain.upper - chain.lower) * rng.uniform(size=chain.dof)
            model.set_arm(handle, client, q)
            pos, quat = model.tip_pose(handle, client)
            T, _, _ = chain.fk(q[None])
            R = np.array(p.getMatrixFromQuaternion(quat)).reshape(3, 3)
            assert np.allclose(T[0, :3, 3], pos, atol=1e-6)
            assert np.allclose(T[0, :3, 2], R[:, 2], atol=1e-6)
    finally:
        p.disconnect(client)


@pytest.mark.parametrize("path", [None, *ARMS])
def test_shell_prefilter_passes_every_reachable_target(path):
    """The chain's own prefilter may only drop what no posture reaches: FK-made targets pass."""
    if path is not None:
        pytest.importorskip("pybullet_data", reason="the public arm URDFs ship with pybullet (pybullet_data)")
    chain = ik.arm_chain(None if path is None else str(path))
    rng = np.random.default_rng(7)
    q = chain.lower + (chain.upper - chain.lower) * rng.uniform(size=(5000, chain.dof))
    T, _, _ = chain.fk(q)
    shell = ik.chain_shell(chain)
    assert np.all(shell.ok(T[:, :3, 3], T[:, :3, 2]))
    # and it is not vacuous: far targets and targets at the shoulder fail
    far = shell.shoulder + np.array([shell.outer + shell.offset + 0.2, 0.0, 0.0])
    assert not shell.ok(far[None], np.array([[1.0, 0.0, 0.0]]))[0]


def test_ik_solves_fk_targets_of_a_six_axis_arm():
    pytest.importorskip("pybullet_data", reason="the public arm URDFs ship with pybullet (pybullet_data)")
    chain = ik.arm_chain(str(ARMS[1]))
    rng = np.random.default_rng(3)
    home = ik.home_posture(chain)
    q = np.clip(home + rng.normal(0, 0.25, size=(40, chain.dof)), chain.lower, chain.upper)
    T, _, _ = chain.fk(q)
    res = ik.solve_in_base(chain, T[:, :3, 3], T[:, :3, 2], restarts=6, seed=0)
    assert res.ok.mean() >= 0.95
    T2, _, _ = chain.fk(res.q[res.ok])
    assert np.all(np.linalg.norm(T2[:, :3, 3] - T[res.ok, :3, 3], axis=1) < 2e-3)


# ----------------------------------------------------------------------------------------
# bad cells: one clear line each
_ARM = """<?xml version="1.0"?>
<robot name="toy">
  <link name="world"/>
  <link name="base_x_link"/><link name="base_y_link"/>
  <link name="base_link"><collision><origin xyz="0 0 0.15"/><geometry>{base}</geometry></collision></link>
  <link name="l1"/><link name="l2"/><link name="pen_tip"/>
  <joint name="base_x" type="prismatic"><parent link="world"/><child link="base_x_link"/><axis xyz="1 0 0"/>
    <limit lower="-100" upper="100" effort="100" velocity="1"/></joint>
  <joint name="base_y" type="prismatic"><parent link="base_x_link"/><child link="base_y_link"/><axis xyz="0 1 0"/>
    <limit lower="-100" upper="100" effort="100" velocity="1"/></joint>
  <joint name="base_yaw" type="continuous"><parent link="base_y_link"/><child link="base_link"/><axis xyz="0 0 1"/>
    <limit effort="100" velocity="1"/></joint>
  <joint name="j1" type="{j1type}"><parent link="base_link"/><child link="l1"/><origin xyz="0 0 1"/><axis xyz="0 0 1"/>
    <limit lower="{lower}" upper="{upper}" effort="10" velocity="{velocity}"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0 0 0.3"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="10" velocity="1"/></joint>
  <joint name="tip" type="fixed"><parent link="l2"/><child link="pen_tip"/><origin xyz="0.3 0 0" rpy="{tip_rpy}"/></joint>
  {extra}
</robot>
"""


def _toy(tmp_path, **kw) -> Path:
    values = dict(base='<box size="0.6 0.8 0.3"/>', j1type="revolute", lower="-3", upper="3", velocity="1",
                  tip_rpy="0 1.5707963 0", extra="")
    values.update(kw)
    path = tmp_path / "toy.urdf"
    path.write_text(_ARM.format(**values))
    return path


def test_toy_arm_is_a_valid_cell(tmp_path):
    cell = C.resolve(_toy(tmp_path), "pen_tip")
    assert cell.arm_joints == ("j1", "j2")
    assert cell.footprint_radius == pytest.approx(0.5, abs=1e-9)       # box 0.6 x 0.8


def test_footprint_of_cylinder_and_mesh(tmp_path):
    cell = C.resolve(_toy(tmp_path, base='<cylinder radius="0.35" length="0.3"/>'), "pen_tip")
    assert cell.footprint_radius == pytest.approx(0.35)
    trimesh = pytest.importorskip("trimesh", reason="trimesh (a dependency) writes the mesh collision geometry")
    trimesh.creation.box(extents=(1.0, 0.4, 0.3)).export(str(tmp_path / "body.stl"))
    cell = C.resolve(_toy(tmp_path, base='<mesh filename="body.stl"/>'), "pen_tip")
    assert cell.footprint_radius == pytest.approx(math.hypot(0.5, 0.2), abs=1e-6)


@pytest.mark.parametrize("kw,tip,words", [
    ({}, "no_such_link", "has no link named 'no_such_link'"),
    ({"tip_rpy": "0 0 0"}, "pen_tip", "z axis 90 deg away from the pen"),
    ({"extra": '<joint name="loop" type="fixed"><parent link="l2"/><child link="l1"/></joint>'}, "pen_tip",
     "kinematic loop"),
    ({"lower": "2", "upper": "-2"}, "pen_tip", "lower limit 2 above its upper limit -2"),
    ({"lower": "nan"}, "pen_tip", "non-finite lower"),
    ({"velocity": "0"}, "pen_tip", "velocity limit 0"),
])
def test_bad_urdf_cells_one_line(tmp_path, kw, tip, words):
    with pytest.raises(InputError) as err:
        C.resolve(_toy(tmp_path, **kw), tip)
    assert words in str(err.value) and "\n" not in str(err.value)


def test_no_movable_joint(tmp_path):
    text = _toy(tmp_path).read_text().replace('type="revolute"', 'type="fixed"')
    path = tmp_path / "stiff.urdf"
    path.write_text(text)
    with pytest.raises(InputError, match="no movable joint"):
        C.resolve(path, "pen_tip")


@pytest.mark.parametrize("body,words", [
    ('urdf = "toy.urdf"\n', "names no tip link"),
    ('tip = "pen_tip"\n', "exactly one of"),
    ('tip = "pen_tip"\nurdf = "missing.urdf"\n', "does not exist"),
    ('tip = "pen_tip"\nurdf = "toy.urdf"\nspeeds = 1\n', "unknown key(s) speeds"),
    ('tip = "pen_tip"\nurdf = "toy.urdf"\n[base]\nfootprint_radius = -1\n', "must be positive"),
    ('tip = "pen_tip"\nurdf = "toy.urdf"\n[arm]\nrest = [0.0]\n', "wants 2 numbers"),
    ('tip = "pen_tip"\nurdf = "toy.urdf"\n[arm]\nvelocity = { j9 = 1.0 }\n', "not an arm joint"),
    ('tip = "pen_tip"\nurdf = "toy.urdf"\n[arm\n', "not valid TOML"),
])
def test_bad_cell_files_one_line(tmp_path, body, words):
    _toy(tmp_path)
    path = tmp_path / "cell.toml"
    path.write_text(body)
    with pytest.raises(InputError) as err:
        C.resolve(path)
    assert words in str(err.value) and "\n" not in str(err.value)


def test_cell_file_overrides(tmp_path):
    _toy(tmp_path)
    path = tmp_path / "cell.toml"
    path.write_text('tip = "pen_tip"\nurdf = "toy.urdf"\n[base]\nfootprint_radius = 0.9\nspeed = 0.7\n'
                    '[arm]\nrest = [0.1, 0.2]\nvelocity = { j2 = 2.5 }\n[scanner]\npose = [0, 0, 2, 0, 0.3, 0]\n')
    cell = C.resolve(path)
    assert cell.footprint_radius == 0.9 and cell.base_speed == 0.7
    assert list(cell.velocity) == [1.0, 2.5] and list(cell.rest) == [0.1, 0.2]
    assert cell.scanner_pose == (0.0, 0.0, 2.0, 0.0, 0.3, 0.0)
    assert list(ik.arm_chain(str(path)).home) == [0.1, 0.2]


def test_cli_bad_cell_is_one_error_line(tmp_path):
    path = tmp_path / "cell.toml"
    _toy(tmp_path, velocity="-1")
    path.write_text('tip = "pen_tip"\nurdf = "toy.urdf"\n')
    out = subprocess.run([sys.executable, "-m", "ssk_cli", "reach", "--robot", str(path), "-o", str(tmp_path / "r.h5")],
                         capture_output=True, text=True, cwd=str(ROOT))
    assert out.returncode == 2
    lines = [line for line in out.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("ssk: error:") and "velocity limit -1" in lines[0]
