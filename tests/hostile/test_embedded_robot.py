"""Issue 22 on top of issue 27: a reach map made for a robot file carries a copy of the robot
(``robot_embedded`` + ``robot_digest``), so `cover` and the stages after it need no --robot and
read no file the artifact names; an altered copy, or one naming a file outside pybullet_data
and ssk's assets (and not among the meshes it carries), is refused in one line."""

from __future__ import annotations

import copy
import hashlib
import json

import numpy as np
import pytest

from ssk_cli import artifacts as A
from ssk_cli.robot import cell as C
from ssk_cli.robot import embedded, model

from .conftest import GOLDEN, one_line

COVER = ["--coverage", "slab", "--no-ik", "--universe", "drawing"]


def _carrying(tmp_path, text: str | None = None, digest: str | None = None):
    """(the golden reach map re-recorded for a URDF file of the built-in robot holding that
    robot's copy, the URDF path); ``text``/``digest`` replace the copy/its digest."""
    urdf = tmp_path / "robot.urdf"
    urdf.write_text(model.urdf_text(0.12))       # the built-in robot with its pen, as a file
    copy_text = embedded.embedding(C.resolve(urdf, "pen_tip"))
    assert copy_text is not None                 # primitives only: nothing outside ssk to name
    text = copy_text if text is None else text
    reach = copy.deepcopy(A.load(GOLDEN / "reach.h5")).replace(
        robot=str(urdf.resolve()), pen_length=0.0, robot_embedded=[text],
        robot_digest=embedded.digest(text) if digest is None else digest)
    A.save(reach, tmp_path / "reach.h5")
    return reach, urdf


def test_the_copy_is_the_robot_file_and_the_built_in_robot_gets_none(tmp_path):
    reach, urdf = _carrying(tmp_path)
    spec = json.loads(reach.robot_embedded[0])
    assert spec["urdf"] == urdf.read_text() and spec["tip"] == "pen_tip" and spec["cell"] == ""
    assert reach.robot_digest == hashlib.sha256(reach.robot_embedded[0].encode()).hexdigest()
    assert embedded.embedding(C.resolve(None)) is None
    # a robot built from the copy is the robot of the file: same joints, limits, footprint
    a, b = C.resolve(urdf, "pen_tip"), embedded.cell_of(str(urdf), reach.robot_embedded[0])
    assert a.arm_joints == b.arm_joints and a.footprint_radius == b.footprint_radius
    assert np.array_equal(a.velocity, b.velocity) and b.source == str(urdf) and b.record() == a.record()


def test_cover_needs_no_robot_and_works_with_the_robot_file_deleted(tmp_path, monkeypatch, ssk):
    monkeypatch.setenv("SSK_CACHE", str(tmp_path / "cache"))
    reach, urdf = _carrying(tmp_path)
    cover = ["cover", GOLDEN / "poses.h5", "--reach", tmp_path / "reach.h5", *COVER]
    with_file = ssk(*cover, "-o", "{d}/a.h5")
    assert with_file.returncode == 0, with_file.stderr.decode()
    urdf.unlink()                                # the copy is all cover needs
    proc = ssk(*cover, "-o", "{d}/b.h5")
    assert proc.returncode == 0, proc.stderr.decode()
    a, b = A.load(ssk.root / "a.h5", A.Plan), A.load(ssk.root / "b.h5", A.Plan)
    assert np.array_equal(a.base_pose, b.base_pose)
    # the plan carries the map and so the copy: the recorded robot stays the file's path
    assert b.reach.robot == reach.robot and b.reach.robot_digest == reach.robot_digest
    assert b.reach.robot_embedded == reach.robot_embedded
    # a plan from the built-in robot's map holds no copy (the goldens stay byte-equal)
    assert A.load(GOLDEN / "plan.h5", A.Plan).reach.robot_embedded is None


def test_an_altered_copy_is_refused_in_one_line(tmp_path, monkeypatch, ssk):
    monkeypatch.setenv("SSK_CACHE", str(tmp_path / "cache"))
    reach, _ = _carrying(tmp_path)
    altered = reach.robot_embedded[0].replace('velocity=\\"', 'velocity=\\"9', 1)
    assert altered != reach.robot_embedded[0]
    _carrying(tmp_path, text=altered, digest=reach.robot_digest)
    one_line(ssk("cover", GOLDEN / "poses.h5", "--reach", tmp_path / "reach.h5", *COVER, "-o", "{d}/p.h5"),
             "robot_digest", "altered")
    assert not (ssk.root / "p.h5").exists()


@pytest.mark.parametrize("name", ["/etc/passwd", "pybullet_data:../../../../../../etc/passwd",
                                  "ssk_assets:../../../../etc/passwd", "relative/mesh.stl"])
def test_a_copy_naming_a_file_outside_is_refused_even_with_its_digest(tmp_path, monkeypatch, ssk, name):
    """The digest guards against a changed copy, not a crafted one (anyone can hash): the files
    a copy names are checked on their own."""
    monkeypatch.setenv("SSK_CACHE", str(tmp_path / "cache"))
    reach, _ = _carrying(tmp_path)
    spec = json.loads(reach.robot_embedded[0])
    spec["urdf"] = spec["urdf"].replace("<geometry>", f'<geometry><mesh filename="{name}"/>', 1)
    _carrying(tmp_path, text=json.dumps(spec))
    one_line(ssk("cover", GOLDEN / "poses.h5", "--reach", tmp_path / "reach.h5", *COVER, "-o", "{d}/p.h5"),
             "outside pybullet_data", "--robot")
    assert not (ssk.root / "p.h5").exists()


def test_a_urdf_naming_a_mesh_that_cannot_be_read_is_not_embedded(tmp_path):
    """A mesh file of the user's own travels with the copy (tests/hostile/test_embedded_meshes.py);
    one that is not there cannot: the next stages ask for --robot as before."""
    import dataclasses

    urdf = tmp_path / "robot.urdf"
    urdf.write_text(model.urdf_text(0.12).replace("<geometry>", '<geometry><mesh filename="meshes/base.stl"/>', 1))
    own = dataclasses.replace(C.resolve(None), builtin=False, urdf=urdf, source=str(urdf))
    assert embedded.embedding(own) is None
    plain = tmp_path / "plain.urdf"               # the same robot without the mesh is embedded
    plain.write_text(model.urdf_text(0.12))
    assert embedded.embedding(dataclasses.replace(own, urdf=plain, source=str(plain))) is not None


def test_robot_overrides_the_copy_and_a_malformed_copy_is_refused(tmp_path, monkeypatch, ssk):
    monkeypatch.setenv("SSK_CACHE", str(tmp_path / "cache"))
    reach, urdf = _carrying(tmp_path)
    cover = ["cover", GOLDEN / "poses.h5", "--reach", tmp_path / "reach.h5", *COVER]
    proc = ssk(*cover, "--robot", urdf, "-o", "{d}/a.h5")
    assert proc.returncode == 0, proc.stderr.decode()
    _carrying(tmp_path, text="not json")
    one_line(ssk(*cover, "-o", "{d}/b.h5"), "embedded robot", "rerun ssk reach")
    with pytest.raises(Exception, match="robot_digest"):
        reach.replace(robot_digest=None).validate()
