"""Cartesian impedance controller: frames, errors, Hooke's law at the wall, limits."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from ssk_cli.geometry import quat_to_matrix
from ssk_cli.sim import experiments as E
from ssk_cli.sim import impedance as I
from ssk_cli.sim import execution as R
from ssk_cli.sim import world as W
from ssk_cli.surface.frames import pen_frames

BASE = (0.0, -0.75, np.pi / 2)


def test_orientation_error_is_the_rotation_vector_to_the_target():
    R_d = Rotation.random(random_state=2).as_matrix()
    for vec in ([0.01, -0.02, 0.005], [0.0, 0.0, 0.03]):
        R_now = Rotation.from_rotvec(-np.array(vec)).as_matrix() @ R_d
        assert np.allclose(I.orientation_error(R_now, R_d), vec, atol=2e-5)
    assert np.allclose(I.orientation_error(R_d, R_d), 0.0)


def test_stroke_targets_pushed_along_minus_normal_at_constant_speed():
    pos = np.column_stack([np.linspace(0, 0.05, 11), np.zeros(11), np.full(11, 1.0)])
    nrm = np.tile([0.0, -1.0, 0.0], (11, 1))
    quat = pen_frames(nrm)
    x, v, Rm, s, _ = R.stroke_targets(pos, nrm, quat, 0.08, 0.05, 0.001)
    assert len(x) == 1000                                  # 5 cm at 5 cm/s, 1 kHz
    assert np.allclose(x[:, 1], 0.08)                      # p' = p - γz n  (Eq. 7)
    assert np.allclose(np.diff(x[:, 0]), 0.05 * 0.001)
    assert np.allclose(v, [0.05, 0.0, 0.0])
    assert np.allclose(Rm[:, :, 2], [0.0, 1.0, 0.0])       # pen z = -normal
    assert s[-1] == pytest.approx(0.05)


@pytest.fixture(scope="module")
def pressed():
    """Press the pen on a flat wall with two axial stiffnesses; record force and torques."""
    import pybullet as p

    wall = E.grid_surface(1.0, 1.0, cells=4)
    quat = pen_frames(np.array([[0.0, -1.0, 0.0]]))[0]
    R_d = quat_to_matrix(quat)
    out = {}
    for k_axial, depth in ((31.25, 0.08), (100.0, 0.03)):
        w = W.create_world(wall.vertices, wall.faces, wall.vertex_normals)
        try:
            x0 = np.array([0.013, -0.01, 1.017])
            W.reset_state(w, BASE, w.rest)
            q0, err, _ = W.solve_ik(w, x0, quat)
            assert err < 1e-4
            W.reset_state(w, BASE, q0)
            W.hold_base(w, BASE)
            ctrl = I.CartesianImpedance(w, I.ImpedanceGains(k_axial=k_axial, d_axial=60.0))
            ctrl.start()
            forces, torques, tips = [], [], []
            target = x0 + np.array([0.0, 0.01 + depth, 0.0])
            for k in range(2500):
                ramp = min(1.0, k / 500)
                ctrl.step(x0 + ramp * (target - x0), R_d, np.zeros(3))
                w.step()
                forces.append(W.pen_contact_force(w))
                torques.append(ctrl.torque.copy())
                tips.append(p.getLinkState(w.body, w.tip, physicsClientId=w.client)[4])
            out[k_axial] = (np.array(forces), np.array(torques), np.array(tips), w.torque_limit.copy(), depth)
        finally:
            w.close()
    return out


def test_contact_force_follows_hooke_k_gamma(pressed):
    for k_axial, (forces, _, tips, _, depth) in pressed.items():
        steady = forces[-500:]
        # the tip rests on the wall (y = 0), the target γz behind it: f = k_z γz
        assert steady.mean() == pytest.approx(k_axial * depth, rel=0.05)
        assert steady.std() < 0.05
        # and the pen's one contact spring is compressed by f / k_pen (its own Hooke's law)
        sunk = steady / W.PEN_CONTACT_STIFFNESS
        assert np.all(np.abs(tips[-500:, 1] - sunk) < 5e-5)


def test_tip_stays_on_target_across_the_pen_axis(pressed):
    forces, _, tips, _, _ = pressed[31.25]
    lateral = tips[-500:][:, [0, 2]] - [0.013, 1.017]
    assert np.abs(lateral).max() < 2e-4


def test_torques_within_the_joint_torque_limits(pressed):
    for forces, torques, _, limit, _ in pressed.values():
        assert np.all(np.abs(torques) <= limit + 1e-9)
