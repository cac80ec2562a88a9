"""Issue 22: a robot whose URDF names mesh files of its own travels whole in its reach map. The
copy (``robot_embedded``) names each mesh ``ssk_mesh:K`` with its size and SHA-256, the bytes go
to ``robot_meshes``, and the later stages rebuild the robot in a private folder under names ssk
chooses, with the user's files gone. A crafted copy (a path for a mesh, an index it does not
hold, altered or oversized bytes) is refused in one line.

The user's robot is pybullet_data's xArm 6 URDF and meshes (STL visuals, OBJ collisions) copied
into a folder of the user's, its ``package://`` names made relative, on the cart of
assets/robots/cells/xarm6_cart.toml. The reach map is the golden one re-recorded for it by the
function ``ssk reach`` attaches the copy with (cli/robot.py ``_with_robot_copy``): ``ssk reach``
of a new arm computes its 3-D reach table, 20 s of CPU, which the copy does not depend on.
"""

from __future__ import annotations

import copy
import dataclasses
import hashlib
import json
import os
import re
import shutil
import tempfile
from pathlib import Path

import numpy as np
import pytest

from ssk_cli import artifacts as A
from ssk_cli.robot import cell as C
from ssk_cli.robot import embedded, model

from .conftest import GOLDEN, one_line

ROOT = Path(__file__).resolve().parents[2]
COVER = ["--coverage", "slab", "--no-ik", "--universe", "drawing"]


def _own_xarm(folder: Path) -> Path:
    """The xArm 6 cell with the arm's URDF and meshes copied into ``folder`` (relative mesh
    names); the cell file's path."""
    pd = pytest.importorskip("pybullet_data", reason="the xArm 6 URDF ships with pybullet (pybullet_data)")
    src = Path(pd.getDataPath()) / "xarm"
    shutil.copytree(src / "xarm_description" / "meshes" / "xarm6", folder / "arm" / "meshes")
    text = (src / "xarm6_robot.urdf").read_text().replace("package://xarm_description/meshes/xarm6/", "meshes/")
    (folder / "arm" / "xarm6.urdf").write_text(text)
    cell = (ROOT / "assets" / "robots" / "cells" / "xarm6_cart.toml").read_text()
    (folder / "cell.toml").write_text(cell.replace("pybullet_data:xarm/xarm6_robot.urdf", "arm/xarm6.urdf"))
    return folder / "cell.toml"


def _carrying(cell: C.Cell, out: Path) -> A.Reach:
    """The golden reach map re-recorded for ``cell`` with the copy ``ssk reach`` attaches, saved to ``out``."""
    from ssk_cli.cli.robot import _with_robot_copy

    base = copy.deepcopy(A.load(GOLDEN / "reach.h5")).replace(robot=cell.source, tip_link=cell.tip, pen_length=0.0)
    reach = _with_robot_copy(base, cell)
    A.save(reach, out)
    return reach


def _tip_poses_and_boxes(urdf: Path, tip: str, qs: dict) -> tuple[np.ndarray, np.ndarray]:
    """pybullet's own kinematics of ``urdf``: (tip pose (K, 7) at each joint setting of ``qs``
    {joint name: (K,) rad}, every link's collision AABB (L, 6) at the first setting)."""
    import pybullet as p

    client = p.connect(p.DIRECT)
    try:
        body = p.loadURDF(str(urdf), useFixedBase=True, physicsClientId=client)
        index = {p.getJointInfo(body, j, physicsClientId=client)[1].decode(): j
                 for j in range(p.getNumJoints(body, physicsClientId=client))}
        tip_index = next(j for j in index.values()
                         if p.getJointInfo(body, j, physicsClientId=client)[12].decode() == tip)
        poses, boxes = [], None
        for k in range(len(next(iter(qs.values())))):
            for name, values in qs.items():
                p.resetJointState(body, index[name], float(values[k]), physicsClientId=client)
            state = p.getLinkState(body, tip_index, computeForwardKinematics=True, physicsClientId=client)
            poses.append([*state[4], *state[5]])
            if boxes is None:
                boxes = np.array([sum(p.getAABB(body, j, physicsClientId=client), ())
                                  for j in range(-1, p.getNumJoints(body, physicsClientId=client))])
        return np.array(poses), boxes
    finally:
        p.disconnect(client)


def test_own_meshes_travel_with_the_map_and_rebuild_the_same_robot(tmp_path, monkeypatch, ssk):
    monkeypatch.setenv("SSK_CACHE", str(tmp_path / "cache"))
    user = tmp_path / "user"
    cell = C.resolve(_own_xarm(user))
    reach = _carrying(cell, tmp_path / "reach.h5")
    spec = json.loads(reach.robot_embedded[0])
    # one entry per distinct mesh file the arm's URDF names, its bytes those of the user's file
    named = sorted(set(re.findall(r'filename="meshes/([^"]+)"', (user / "arm" / "xarm6.urdf").read_text())))
    assert len(spec["meshes"]) == len(named) == 14
    files = [(user / "arm" / "meshes" / n).read_bytes() for n in named]
    assert sorted(m["sha256"] for m in spec["meshes"]) == sorted(hashlib.sha256(b).hexdigest() for b in files)
    assert {m["suffix"] for m in spec["meshes"]} == {".stl", ".obj"}
    assert sum(m["bytes"] for m in spec["meshes"]) == sum(map(len, files))
    names = set(re.findall(r'filename="([^"]*)"', spec["urdf"]))
    assert names == {f"ssk_mesh:{k}" for k in range(14)}        # no path of the user's is named
    assert reach.robot_digest == hashlib.sha256(reach.robot_embedded[0].encode()).hexdigest()
    # pybullet's kinematics and collision boxes of the user's robot, before its files go
    rng = np.random.default_rng(0)
    qs = {name: rng.uniform(-1.0, 1.0, 5) for name in cell.arm_joints}
    want_pose, want_box = _tip_poses_and_boxes(cell.urdf, cell.tip, qs)
    shutil.rmtree(user)
    shutil.rmtree(tmp_path / "cache")          # the composed URDF ssk made of the cell, too
    rebuilt = embedded.cell_of(cell.source, reach.robot_embedded[0], meshes=embedded.unpack(reach.robot_meshes))
    folder = rebuilt.urdf.parent
    assert folder.stat().st_mode & 0o777 == 0o700
    assert sorted(p.name for p in folder.iterdir()) == sorted(
        ["robot.urdf", *(f"mesh-{k:03d}{spec['meshes'][k]['suffix']}" for k in range(14))])
    got_pose, got_box = _tip_poses_and_boxes(rebuilt.urdf, rebuilt.tip, qs)
    assert np.allclose(got_pose, want_pose, atol=1e-12) and np.allclose(got_box, want_box, atol=1e-12)
    assert rebuilt.arm_joints == cell.arm_joints and rebuilt.record() == cell.record()
    # cover and simulate with no --robot: the map's copy is the robot
    proc = ssk("cover", GOLDEN / "poses.h5", "--reach", tmp_path / "reach.h5", *COVER, "-o", "{d}/plan.h5")
    assert proc.returncode == 0, proc.stderr.decode()
    plan = A.load(ssk.root / "plan.h5", A.Plan)
    assert np.array_equal(plan.reach.robot_meshes, reach.robot_meshes)
    line = _line_plan(reach, height=1.0)
    A.save(line, tmp_path / "line.h5")
    proc = ssk("simulate", tmp_path / "line.h5", "--no-localize", "-o", "{d}/run.h5")
    assert proc.returncode == 0, proc.stderr.decode()
    run = A.load(ssk.root / "run.h5", A.Run)
    assert run.complete and run.contact_ratio >= 0.99 and abs(run.force_mean - 2.5) < 0.2


def _line_plan(reach: A.Reach, height: float) -> A.Plan:
    """A 4 cm line at ``height`` m on a plane, one base 0.52 m before it (tests/cli/test_robot_force.py),
    for the robot ``reach`` carries."""
    from ssk_cli.sim import experiments as E

    wall = E.grid_surface(1.0, 1.0, centre=(0.0, 0.0, height), cells=10)
    poses = E.poses_on(wall, E.line_strokes([((-0.02, 0.0), (0.02, 0.0))]))
    plan = E.single_base_plan(poses, base_pose=(0.0, -0.52, np.pi / 2))
    carried = dataclasses.replace(plan.reach, **{k: getattr(reach, k) for k in (
        "robot", "tip_link", "pen_length", "robot_embedded", "robot_digest", "robot_meshes")})
    return dataclasses.replace(plan, reach=carried).validate()


# ---- hostile copies: a small robot of the user's own (the built-in arm, its base's look an STL file) ----
def _box_stl(path: Path, size=(0.96, 0.79, 0.28)) -> None:
    import trimesh

    path.parent.mkdir(parents=True, exist_ok=True)
    trimesh.creation.box(extents=size).export(str(path))


def _small_robot(folder: Path) -> C.Cell:
    """The built-in robot as a URDF file whose base's visual is the user's STL ``meshes/base.stl``."""
    _box_stl(folder / "meshes" / "base.stl")
    text = model.urdf_text(0.12).replace('<geometry><box size="0.96 0.79 0.28"/></geometry>',
                                          '<geometry><mesh filename="meshes/base.stl"/></geometry>', 1)
    (folder / "robot.urdf").write_text(text)
    return C.resolve(folder / "robot.urdf", "pen_tip")


def _rewritten(tmp_path, *, urdf=None, meshes=None, packed=None) -> Path:
    """A copy-carrying map of the small robot, its copy's URDF text changed by ``urdf`` (a
    function of the text), its mesh list by ``meshes`` (of the list) and its packed bytes by
    ``packed`` (of the array); the digest recomputed (anyone can hash): the map's path."""
    reach = _carrying(_small_robot(tmp_path / "user"), tmp_path / "reach.h5")
    spec = json.loads(reach.robot_embedded[0])
    if urdf is not None:
        spec["urdf"] = urdf(spec["urdf"])
    if meshes is not None:
        spec["meshes"] = meshes(spec["meshes"])
    text = json.dumps(spec, sort_keys=True)
    values = reach.robot_meshes if packed is None else packed(reach.robot_meshes.copy())
    out = tmp_path / "crafted.h5"
    A.save(reach.replace(robot_embedded=[text], robot_digest=embedded.digest(text), robot_meshes=values), out)
    return out


HOSTILE = {
    "a path for a mesh": (dict(urdf=lambda t: t.replace("ssk_mesh:0", "ssk_mesh:../../etc/passwd")), "does not hold"),
    "an absolute path": (dict(urdf=lambda t: t.replace("ssk_mesh:0", "/etc/passwd")), "outside pybullet_data"),
    "an index it does not hold": (dict(urdf=lambda t: t.replace("ssk_mesh:0", "ssk_mesh:7")), "does not hold"),
    "a mesh its URDF does not name": (dict(meshes=lambda m: m + [{"suffix": ".stl", "bytes": 0,
                                                                  "sha256": hashlib.sha256(b"").hexdigest()}]),
                                      "does not name"),
    "a name in the mesh list": (dict(meshes=lambda m: [{**m[0], "name": "../../x.stl"}]), "mesh list"),
    "a suffix ssk does not write": (dict(meshes=lambda m: [{**m[0], "suffix": "/../x"}]), "mesh list"),
    "altered bytes": (dict(packed=lambda v: np.r_[v[:-1] ^ 1, v[-1:]]), "sha-256"),
    "missing bytes": (dict(packed=lambda v: v[:-1]), "altered"),
    "extra bytes": (dict(packed=lambda v: np.r_[v, 0]), "altered"),
}


@pytest.mark.parametrize("case", list(HOSTILE))
def test_a_crafted_copy_is_refused_in_one_line(tmp_path, monkeypatch, ssk, case):
    monkeypatch.setenv("SSK_CACHE", str(tmp_path / "cache"))
    change, fragment = HOSTILE[case]
    crafted = _rewritten(tmp_path, **change)
    temp = tempfile.gettempdir()
    before = set(os.listdir(temp))
    one_line(ssk("cover", GOLDEN / "poses.h5", "--reach", crafted, *COVER, "-o", "{d}/p.h5"), fragment)
    assert not (ssk.root / "p.h5").exists()
    # refused before anything is written: no private folder was made
    assert not {n for n in set(os.listdir(temp)) - before if n.startswith("ssk-robot-")}


def test_meshes_over_the_cap_are_not_carried_and_a_map_holding_more_is_refused(tmp_path, monkeypatch, ssk):
    import warnings

    from ssk_cli import tolerances
    from ssk_cli.cli.robot import _with_robot_copy
    from ssk_cli.errors import SskWarning

    monkeypatch.setenv("SSK_CACHE", str(tmp_path / "cache"))
    cell = _small_robot(tmp_path / "user")
    size = (tmp_path / "user" / "meshes" / "base.stl").stat().st_size
    crafted = _rewritten(tmp_path)                     # a map made under the real cap
    monkeypatch.setattr(tolerances, "EMBED_MESH_MAX_BYTES", size - 1)
    with pytest.warns(SskWarning, match="pass --robot .* simplify its meshes") as caught:
        art = _with_robot_copy(copy.deepcopy(A.load(GOLDEN / "reach.h5")).replace(robot=cell.source), cell)
    assert art.robot_embedded is None and art.robot_meshes is None
    assert "MB a reach map carries" in str(caught[0].message)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        one_line(ssk("cover", GOLDEN / "poses.h5", "--reach", crafted, *COVER, "-o", "{d}/p.h5"), "MB")


def test_a_file_that_is_no_mesh_or_cannot_be_read_is_not_copied(tmp_path):
    cell = _small_robot(tmp_path)
    text = (tmp_path / "robot.urdf").read_text()
    for name, why in (("meshes/none.stl", "no file"), ("libplugin.so", "neither a mesh"),
                      ("meshes", "neither a mesh")):
        (tmp_path / "other.urdf").write_text(text.replace("meshes/base.stl", name))
        with pytest.raises(embedded.NotEmbedded, match=why):
            embedded.robot_copy(dataclasses.replace(cell, urdf=tmp_path / "other.urdf"))
    # a symlink of the user's to a mesh is the user's file: followed when copying (ROS workspaces link meshes)
    os.symlink(tmp_path / "meshes" / "base.stl", tmp_path / "meshes" / "link.stl")
    (tmp_path / "other.urdf").write_text(text.replace("meshes/base.stl", "meshes/link.stl"))
    got = embedded.robot_copy(dataclasses.replace(cell, urdf=tmp_path / "other.urdf"))
    assert got.meshes == (tmp_path / "meshes" / "base.stl").read_bytes()


def test_the_private_folder_replaces_and_follows_nothing(tmp_path):
    """Files are written new (O_EXCL | O_NOFOLLOW): a link planted under a name ssk writes is
    neither followed nor replaced."""
    victim = tmp_path / "victim"
    victim.write_bytes(b"keep")
    os.symlink(victim, tmp_path / "mesh-000.stl")
    with pytest.raises(OSError):
        embedded._write_new(tmp_path, "mesh-000.stl", b"mesh")
    assert victim.read_bytes() == b"keep"
    folder = embedded._private_folder()
    assert folder.stat().st_mode & 0o777 == 0o700 and not any(folder.iterdir())
    embedded._remove(folder, os.getpid() + 1)          # a forked worker leaves it to its parent
    assert folder.is_dir()
    embedded._remove(folder, os.getpid())
    assert not folder.exists()


def test_a_copy_without_meshes_is_unchanged(tmp_path):
    """A URDF naming only pybullet_data's or ssk's files keeps the copy it had (no 'meshes', no bytes)."""
    urdf = tmp_path / "robot.urdf"
    urdf.write_text(model.urdf_text(0.12))
    got = embedded.robot_copy(C.resolve(urdf, "pen_tip"))
    assert set(json.loads(got.text)) == {"cell", "urdf", "tip", "name"} and got.meshes == b""
    assert embedded.pack(got.meshes) is None
    data = bytes(range(256)) * 3 + b"abc"
    assert embedded.unpack(embedded.pack(data))[:len(data)] == data
