"""The simulator's compiled kinematics are the planner's Pinocchio model: forward kinematics, Jacobian, log3 and the
damped inverse checked against Pinocchio / numpy on random configurations (including rotations near pi)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from arto_exec.robot.sim import kernels as K
from arto_exec.robot.sim.arm import DLS_LAMBDA2, Arm


@pytest.fixture(scope="module")
def arm():
    return Arm(np.deg2rad([-90.0, -100.0, 110.0, -100.0, -90.0, 0.0]))


def test_forward_kinematics_and_jacobian_equal_pinocchio(arm):
    data = arm.model.createData()
    rng = np.random.default_rng(0)
    for q in rng.uniform(-2 * np.pi, 2 * np.pi, (300, 6)):
        arm.q = q
        arm.update()
        pin.forwardKinematics(arm.model, data, q)
        M = pin.updateFramePlacement(arm.model, data, arm.fid)
        np.testing.assert_allclose(arm.p, M.translation, atol=1e-12)
        np.testing.assert_allclose(arm.R, M.rotation, atol=1e-12)
        J = pin.computeFrameJacobian(arm.model, data, q, arm.fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        Jk = np.empty((6, 6))
        K.jacobian(arm.st[K.ST_JOINTS:], arm.out[:3], Jk)
        np.testing.assert_allclose(Jk, J, atol=1e-12)


def _rotation(axis, angle):
    return pin.exp3(np.asarray(axis, float) / np.linalg.norm(axis) * angle)


@pytest.mark.parametrize("angle", [0.0, 1e-9, 1e-4, 0.5, 2.0, np.pi - 1e-3, np.pi - 1e-7, np.pi])
def test_log3_gives_the_ur_rotation_vector(angle):
    rng = np.random.default_rng(1)
    out = np.zeros(K.OUT_SIZE)
    for axis in rng.normal(size=(40, 3)):
        R = _rotation(axis, angle)
        K.log3(R, out)
        w = out[K.OUT_W:K.OUT_W + 3].copy()
        assert np.linalg.norm(w) <= np.pi + 1e-12  # the UR reports angles in [0, pi]
        np.testing.assert_allclose(pin.exp3(w), R, atol=1e-9)  # the same rotation (at pi: +w and -w are)
        if angle < np.pi - 1e-3:
            np.testing.assert_allclose(w, pin.log3(R), atol=1e-9)


def test_damped_inverse_is_the_dls_solution():
    rng = np.random.default_rng(2)
    for _ in range(50):
        J = rng.normal(size=(6, 6))
        out = np.empty((6, 6))
        K.dls_inverse(J, DLS_LAMBDA2, out)
        np.testing.assert_allclose(out, J.T @ np.linalg.inv(J @ J.T + DLS_LAMBDA2 * np.eye(6)), atol=1e-9)


def test_joint_speed_limit_scales_all_joints_together():
    q, qd = np.zeros(6), np.array([1.0, -6.0, 2.0, 0.0, 0.5, 3.0])
    K.integrate(q, qd, 0.002, 3.0)
    np.testing.assert_allclose(qd, [0.5, -3.0, 1.0, 0.0, 0.25, 1.5])  # direction kept, the fastest at the limit
    np.testing.assert_allclose(q, qd * 0.002)


def test_twist_tracking_moves_the_tcp_along_the_commanded_twist(arm):
    arm.q = np.deg2rad([-90.0, -100.0, 110.0, -100.0, -90.0, 0.0])
    arm.update()
    p0, R0 = arm.p, arm.R
    cmd = np.array([0.01, 0.0, 0.0, 0.0, 0.0, 0.0])
    for _ in range(500):  # 1 s at 10 mm/s along base x, no rotation
        K.arm_twist(arm.q, arm.qd, cmd, arm.kin, arm.st, arm.out, arm.par, 0.002)
    arm.unpack()
    d = arm.p - p0
    assert 0.0095 < d[0] < 0.0100  # the first-order lag costs TWIST_LAG_S of travel
    assert np.abs(d[1:]).max() < 2e-5
    assert np.abs(arm.R - R0).max() < 1e-4
