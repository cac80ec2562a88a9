"""The crafted artifacts of issue 27 one by one, each against an independent truth: a mirrored
Ω, a wall of one point, lift heights off the lift, a layer -1, times of 1e300 s, NaN inside a
plan, a reach map pointing at a file nobody named (class 1)."""

from __future__ import annotations

import copy
import json
import shutil

import numpy as np
import pytest

from ssk_cli import artifacts as A
from ssk_cli.errors import ArtifactError
from ssk_cli.robot import model

from .conftest import GOLDEN, one_line


def _unchecked(art: A.Artifact, path, monkeypatch) -> None:
    """Write ``art`` as ssk would (valid digest) but without validating it first."""
    monkeypatch.setattr(A.Artifact, "validate", lambda self: self)
    A.save(art, path)
    monkeypatch.undo()


def _golden(name: str) -> A.Artifact:
    return copy.deepcopy(A.load(GOLDEN / name))


def test_a_mirrored_uv_is_refused_and_its_mirror_image_accepted(tmp_path, monkeypatch, ssk):
    uv = _golden("uv.h5")
    mirrored = uv.replace(uv=uv.uv * [-1.0, 1.0])
    _unchecked(mirrored, tmp_path / "mirrored.h5", monkeypatch)
    one_line(ssk("place", GOLDEN / "points.h5", tmp_path / "mirrored.h5", "-o", "{d}/p.h5"), "mirrored")
    # mirroring twice (u and v negated = a half turn) is a rotation, not a mirror: accepted
    turned = uv.replace(uv=-uv.uv).validate()
    assert turned.uv.shape == uv.uv.shape
    # the same mirror with each triangle's 3-D winding reversed too is consistent again
    both = uv.replace(uv=uv.uv * [-1.0, 1.0], faces=uv.faces[:, ::-1].copy(),
                      vertex_normals=-uv.vertex_normals)
    both.validate()


def test_a_wall_of_one_point_covers_nothing(tmp_path, monkeypatch, ssk):
    poses = _golden("poses.h5")
    s = poses.surface
    point = s.replace(vertices=np.repeat(s.vertices[:1], 3, axis=0), faces=np.array([[0, 1, 2]]),
                      vertex_normals=s.vertex_normals[:3], uv=s.uv[:3], face_conformal=np.ones(1),
                      face_area_ratio=np.ones(1), flipped_faces=0)
    crafted = poses.replace(surface=point, face=np.zeros(len(poses.face), np.int64))
    _unchecked(crafted, tmp_path / "point.h5", monkeypatch)
    one_line(ssk("cover", tmp_path / "point.h5", "--reach", GOLDEN / "reach.h5", "--coverage", "slab", "--no-ik",
                 "-o", "{d}/plan.h5"), "positive area")
    assert not (ssk.root / "plan.h5").exists()
    with pytest.raises(ArtifactError, match="positive area"):   # a line too
        A.Surface(vertices=[[0, 0, 0], [1, 0, 0], [2, 0, 0]], faces=[[0, 1, 2]], vertex_normals=[[0, -1, 0]] * 3,
                  area=1.0).validate()


@pytest.mark.parametrize("change, words", [
    (lambda p: p.replace(base_lift=np.r_[50.0, -5.0 * np.ones(len(p.base_pose) - 1)], lift_min=0.0, lift_max=1.0),
     ["base_lift", "lift_max"]),
    (lambda p: p.replace(run_layer=np.full(len(p.sequence), -1)), ["run_layer", "poses:L"]),
    (lambda p: p.replace(estimated_time=1e300), ["estimated_time"]),
    (lambda p: p.replace(pen_lift=float("nan")), ["pen_lift", "NaN"]),
    (lambda p: p.replace(covered_fraction=1.5), ["covered_fraction"]),
    (lambda p: p.replace(sequence=np.c_[p.sequence[:, :3], np.full(len(p.sequence), 7)]), ["sequence", "column 3"]),
], ids=["lift 50 m and -5 m", "layer -1", "1e300 s", "NaN pen lift", "covered 150 %", "reversed 7"])
def test_a_plan_with_a_value_off_its_range_exports_nothing(change, words, tmp_path, monkeypatch, ssk):
    _unchecked(change(_golden("plan.h5")), tmp_path / "plan.h5", monkeypatch)
    for argv in (["export", tmp_path / "plan.h5", "-o", "{d}/out", "--format", "json"],
                 ["render", tmp_path / "plan.h5", "-o", "{d}/o.png"], ["view", tmp_path / "plan.h5", "-o", "{d}/o.html"]):
        one_line(ssk(*argv), *words)
    assert not (ssk.root / "out").exists()


def test_a_negative_sigma_ratio_is_refused(tmp_path, monkeypatch, ssk):
    uv = _golden("uv.h5")
    _unchecked(uv.replace(face_conformal=-uv.face_conformal), tmp_path / "uv.h5", monkeypatch)
    one_line(ssk("render", tmp_path / "uv.h5", "-o", "{d}/o.png"), "face_conformal")


def test_the_golden_plan_exports_strict_json(ssk):
    """Every number of plan.json is finite (strict JSON: no NaN or Infinity tokens)."""
    proc = ssk("export", GOLDEN / "plan.h5", "-o", "{d}/out", "--format", "json")
    assert proc.returncode == 0, proc.stderr.decode()
    for f in (ssk.root / "out").iterdir():
        json.loads(f.read_text(), parse_constant=lambda c, f=f: pytest.fail(f"{c} in {f.name}"))


def test_info_json_prints_null_for_a_value_not_measured(tmp_path, monkeypatch, ssk):
    run = _golden("run.h5")
    _unchecked(run.replace(ink_gap_max=float("nan")), tmp_path / "run.h5", monkeypatch)
    proc = ssk("info", "--json", tmp_path / "run.h5")
    assert proc.returncode == 0, proc.stderr.decode()
    doc = json.loads(proc.stdout, parse_constant=lambda c: pytest.fail(f"{c} in ssk info --json"))
    assert doc["attributes"]["ink_gap_max"] is None
    assert doc["attributes"]["force_mean"] == pytest.approx(run.force_mean)


# ---- files an artifact points at ---------------------------------------------------------
def test_a_reach_map_naming_a_urdf_is_read_only_when_the_user_names_it(tmp_path, monkeypatch, ssk):
    urdf = tmp_path / "robot.urdf"
    urdf.write_text(model.urdf_text(0.12))       # the built-in robot with its pen, as a file
    reach = _golden("reach.h5").replace(robot=str(urdf), pen_length=0.0)
    A.save(reach, tmp_path / "reach.h5")
    cover = ["cover", GOLDEN / "poses.h5", "--reach", tmp_path / "reach.h5", "--coverage", "slab", "--no-ik",
             "--universe", "drawing"]
    one_line(ssk(*cover, "-o", "{d}/a.h5"), "--robot", "robot.urdf")
    other = tmp_path / "other.urdf"
    shutil.copy(model.DEFAULT_URDF, other)
    one_line(ssk(*cover, "--robot", other, "-o", "{d}/b.h5"), "not for --robot")
    assert not (ssk.root / "a.h5").exists() and not (ssk.root / "b.h5").exists()
    proc = ssk(*cover, "--robot", urdf, "-o", "{d}/c.h5")
    assert proc.returncode == 0, proc.stderr.decode()
    assert A.load(ssk.root / "c.h5").reach.robot == str(urdf)


def test_a_plan_naming_a_file_is_refused_by_simulate_and_export(tmp_path, monkeypatch, ssk):
    plan = _golden("plan.h5")
    plan = plan.replace(reach=plan.reach.replace(robot="/etc/passwd.urdf"))
    A.save(plan, tmp_path / "plan.h5")
    one_line(ssk("simulate", tmp_path / "plan.h5", "-o", "{d}/run.h5"), "--robot", "passwd")
    one_line(ssk("export", tmp_path / "plan.h5", "-o", "{d}/out"), "--robot", "passwd")
    one_line(ssk("export", GOLDEN / "plan.h5", "--robot", tmp_path / "x.urdf", "-o", "{d}/out"), "built-in")
