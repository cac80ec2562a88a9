"""``ssk localize`` on scans written to files, and ``ssk simulate --base-error`` bad input."""

from __future__ import annotations

import json

import numpy as np
import pytest

from ssk_cli import artifacts as A
from ssk_cli.sim import experiments as E
from ssk_cli.sim import localize as L
from tests.conftest import assert_one_line_error, run_ssk

BASES = [(-0.12, -0.72, np.pi / 2), (0.12, -0.72, np.pi / 2)]


def _plan(depth):
    wall = E.grid_surface(3.0, 2.0, centre=(0.0, 0.0, 1.0), cells=40, depth=depth)
    poses = E.poses_on(wall, E.line_strokes([((-0.05, 0.0), (0.05, 0.0))]))
    return E.split_plan(poses, BASES), wall


def _write_scan(path, wall, pose, sensor=L.Sensor()):
    with L.Scanner(wall.vertices, wall.faces) as scanner:
        pts = scanner.scan(pose, sensor, np.random.default_rng(1))
    np.savetxt(path, pts)
    return path


@pytest.fixture(scope="module")
def wave_case(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("loc")
    plan, wall = _plan(lambda X, Z: 0.08 * np.cos(2 * np.pi * X / 1.2))
    A.save(plan, tmp / "plan.h5")
    true = np.array(BASES[1]) + [-0.025, 0.018, np.radians(-1.5)]
    return tmp, _write_scan(tmp / "scan.xyz", wall, true), true


def test_localize_prints_the_corrected_pose(wave_case):
    tmp, scan, true = wave_case
    proc = run_ssk("localize", scan, tmp / "plan.h5", "--base", "1", "-o", tmp / "pose.json")
    assert proc.returncode == 0, proc.stderr.decode()
    out = json.loads((tmp / "pose.json").read_text())
    assert np.hypot(*(np.array(out["pose"][:2]) - true[:2])) < 5e-4
    assert abs(out["pose"][2] - true[2]) < np.radians(0.03)
    assert out["planned"] == pytest.approx(list(BASES[1]))
    assert out["constrained_dof"] == 3 and out["unconstrained"] == [] and out["fixed_by"] == ["shape"] * 3
    assert out["base_error"] == [0.03, 2.0] and out["mount_used"][0] == -0.30   # the defaults
    assert 0.5e-3 < out["residual_rms"] < 1.5e-3
    assert "residual" in proc.stderr.decode() and "3/3 directions" in proc.stderr.decode()


def test_localize_refuses_a_plane_seen_edge_on(tmp_path):
    plan, wall = _plan(None)
    A.save(plan, tmp_path / "plan.h5")
    scan = _write_scan(tmp_path / "line.xyz", wall, BASES[0], L.Sensor(fov_deg=(0.2, 60.0), rays=(2, 300)))
    proc = run_ssk("localize", scan, tmp_path / "plan.h5", "--base", "0", "-o", tmp_path / "pose.json")
    assert_one_line_error(proc, "matches many base poses equally")
    assert not (tmp_path / "pose.json").exists()


def test_localize_bad_inputs(wave_case):
    tmp, scan, _ = wave_case
    assert_one_line_error(run_ssk("localize", scan, tmp / "plan.h5", "--base", "5"), "--base 5", "0..1")
    assert_one_line_error(run_ssk("localize", scan, tmp / "plan.h5", "--base", "0", "--sensor-pose", "1,2,3"),
                          "--sensor-pose", "6")
    # a wrong mount: the scan lands nowhere near the wall
    assert_one_line_error(run_ssk("localize", scan, tmp / "plan.h5", "--base", "0", "--sensor-pose",
                                  "0,0,1.6,0,0.35,3.1416"), "wall")


def test_simulate_refuses_a_bad_base_error(wave_case):
    tmp, _, _ = wave_case
    assert_one_line_error(run_ssk("simulate", tmp / "plan.h5", "--base-error", "0.03"), "--base-error", "2")
    assert_one_line_error(run_ssk("simulate", tmp / "plan.h5", "--base-error", "-0.01,2"), "--base-error")


def test_simulate_with_base_error_on_a_flat_wall_warns_of_the_free_direction(tmp_path):
    wall = E.grid_surface(8.0, 2.0, centre=(0.0, 0.0, 1.0), cells=40)     # its ends out of the scanner's view
    plan = E.single_base_plan(E.poses_on(wall, E.line_strokes([((0.0, 0.013), (0.02, 0.013))])))
    A.save(plan, tmp_path / "plan.h5")
    proc = run_ssk("simulate", tmp_path / "plan.h5", "--base-error", "0.01,0.5", "--seed", "4", "-o", tmp_path / "run.h5")
    assert proc.returncode == 0, proc.stderr.decode()
    err = proc.stderr.decode()
    assert "does not constrain sliding along" in err and "localised: residual" in err
    run = A.load(tmp_path / "run.h5", A.Run)
    assert run.localized and run.localize_unconstrained == 1 and run.base_error_xy == 0.01
    # the scan fixed the distance to the wall (world y) and the yaw, not the slide along it (x)
    assert run.base_believed[0, 0] == pytest.approx(plan.base_pose[0, 0], abs=1e-12)
    assert run.base_believed[0, 1] == pytest.approx(run.base_true[0, 1], abs=5e-4)
    assert run.base_believed[0, 2] == pytest.approx(run.base_true[0, 2], abs=np.radians(0.03))
    assert run.provenance["parameters"]["base_error"] == [0.01, 0.5]


def test_simulate_takes_the_sensor_mount(wave_case):
    tmp, _, _ = wave_case
    assert_one_line_error(run_ssk("simulate", tmp / "plan.h5", "--sensor-pose", "1,2,3"), "--sensor-pose", "6")
    # a scanner mounted looking backwards sees no wall: with base error there is nothing to draw from
    proc = run_ssk("simulate", tmp / "plan.h5", "--base-error", "0.01,0.5", "--sensor-pose", "-0.3,0,1.6,0,0.35,3.1416",
                   "-o", tmp / "back.h5")
    assert_one_line_error(proc, "does not see the wall", "--sensor-pose")
    assert not (tmp / "back.h5").exists()
    # a lower, flatter mount still sees the wave; the run records the mount it used
    proc = run_ssk("simulate", tmp / "plan.h5", "--base-error", "0.01,0.5", "--sensor-pose", "-0.3,0,1.2,0,0.2,0",
                   "-o", tmp / "low.h5")
    assert proc.returncode == 0, proc.stderr.decode()
    run = A.load(tmp / "low.h5", A.Run)
    assert run.provenance["parameters"]["sensor_pose"] == [-0.3, 0.0, 1.2, 0.0, 0.2, 0.0]
    assert run.localize_unconstrained == 0 and np.abs(run.base_believed - run.base_true)[:, :2].max() < 1e-3
