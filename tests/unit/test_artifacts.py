"""The artifact layer: round trips, validation, versioned reading, atomic writes."""

import io
import json

import h5py
import numpy as np
import pytest

from ssk_cli import artifacts as A
from ssk_cli.errors import ArtifactError, InputError


def small_strokes():
    seg = np.array([[[0, 0], [0.01, 0], [0.02, 0], [0.03, 0]],
                    [[0.03, 0], [0.03, 0.01], [0.03, 0.02], [0.03, 0.03]]], float)
    return A.Strokes(segments=seg, segment_stroke=[0, 0], segment_pressure=[[1, 1], [1, 0.5]],
                     stroke_layer=[0], layer_color=["#000000"], width=0.03, height=0.03)


def test_round_trip_keeps_arrays_attributes_and_provenance():
    s = small_strokes()
    s.provenance = A.make_provenance([("a.svg", b"<svg/>")], {"fills": "outline"}, seed=3)
    back = A.from_bytes(A.to_bytes(s))
    assert isinstance(back, A.Strokes)
    np.testing.assert_array_equal(back.segments, s.segments)
    assert back.layer_color == ["#000000"]
    assert back.width == pytest.approx(0.03)
    assert back.provenance["inputs"][0]["sha256"] == A.sha256_bytes(b"<svg/>")
    assert back.provenance["seed"] == 3


def test_schema_and_version_attributes_written():
    data = A.to_bytes(small_strokes())
    with h5py.File(io.BytesIO(data), "r") as h5:
        assert h5.attrs["ssk_schema"] == "ssk.strokes/1"
        assert "ssk_version" in h5.attrs
        json.loads(h5.attrs["provenance"])


def test_same_artifact_same_bytes():
    assert A.to_bytes(small_strokes()) == A.to_bytes(small_strokes())


def test_shape_mismatch_refused():
    s = small_strokes()
    s.segment_stroke = np.array([0, 0, 0])
    with pytest.raises(ArtifactError, match="K"):
        s.validate()


def test_nan_refused():
    s = small_strokes()
    s.segments[0, 0, 0] = np.nan
    with pytest.raises(ArtifactError, match="NaN"):
        s.validate()


def test_decreasing_stroke_index_refused():
    s = small_strokes()
    s.segment_stroke = np.array([1, 0])
    s.stroke_layer = np.array([0, 0])
    with pytest.raises(ArtifactError, match="non-decreasing"):
        s.validate()


def test_wrong_kind_refused():
    data = A.to_bytes(small_strokes())
    with pytest.raises(ArtifactError, match="needs ssk.points/1"):
        A.read_artifact("x.h5", A.Points, data=data)


def test_newer_major_refused_with_clear_message():
    buf = io.BytesIO(A.to_bytes(small_strokes()))
    with h5py.File(buf, "r+") as h5:
        h5.attrs["ssk_schema"] = "ssk.strokes/9"
    with pytest.raises(ArtifactError, match="cannot read"):
        A.from_bytes(buf.getvalue())


def test_missing_dataset_refused():
    buf = io.BytesIO(A.to_bytes(small_strokes()))
    with h5py.File(buf, "r+") as h5:
        del h5["segments"]
    with pytest.raises(ArtifactError, match="segments"):
        A.from_bytes(buf.getvalue())


def test_not_hdf5_refused():
    with pytest.raises(ArtifactError, match="not an HDF5"):
        A.from_bytes(b"hello")
    with pytest.raises(ArtifactError, match="empty"):
        A.from_bytes(b"")


def test_subclass_accepted_where_parent_wanted():
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], float)
    uv = A.UV(vertices=v, faces=[[0, 1, 2]], vertex_normals=[[0, 0, 1]] * 3, area=0.5,
              uv=v[:, :2], face_conformal=[1.0], face_area_ratio=[1.0])
    back = A.read_artifact("uv.h5", A.Surface, data=A.to_bytes(uv))
    assert isinstance(back, A.UV)


def test_atomic_write_leaves_existing_file_on_failure(tmp_path, monkeypatch):
    target = tmp_path / "out.h5"
    target.write_bytes(b"old")

    def boom(*a, **k):
        raise RuntimeError("disk full")

    monkeypatch.setattr(A.os, "replace", boom)
    with pytest.raises(RuntimeError):
        A.write_atomic(target, b"new")
    assert target.read_bytes() == b"old"
    assert [p.name for p in tmp_path.iterdir()] == ["out.h5"]


def test_missing_input_file(tmp_path):
    with pytest.raises(InputError, match="no such file"):
        A.read_bytes(tmp_path / "none.h5")


def test_plan_views_decode_runs_and_measure_pen_down_length():
    from ssk_cli.sim import experiments as E

    surface = E.grid_surface(0.4, 0.4, cells=4)
    lines = E.line_strokes([((-0.1, 0.0), (0.1, 0.0)), ((0.0, -0.1), (0.0, 0.1))], spacing=0.01)
    plan = E.single_base_plan(E.poses_on(surface, lines))
    # two straight 0.2 m strokes on a flat wall: 0.4 m pen-down (analytic)
    assert plan.runs_length() == pytest.approx(0.4, abs=1e-9)
    runs = plan.runs()
    assert [len(r) for r in runs] == [len(lines[0]), len(lines[1])]
    assert (np.concatenate(runs) == np.arange(len(plan.poses.position))).all()
    flipped = plan.sequence.copy()
    flipped[1, 3] = 1
    assert (A.sequence_run_points(flipped[1]) == runs[1][::-1]).all()
    assert (plan.runs_of_base(0) == [0, 1]).all()
    # a run that crossed a stroke boundary would not count the jump between strokes
    joined = np.array([[0, 0, len(plan.poses.position) - 1, 0]])
    assert A.runs_length(joined, plan.poses.position, plan.poses.stroke) == pytest.approx(0.4, abs=1e-9)
