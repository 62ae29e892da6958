"""The simulated UR5e arm: the planner's Pinocchio model, joint tracking of servo targets, TCP twist tracking.

Tracking figures are modelled, not fitted (the real recordings hold force-mode actions only):
- ``servoJ``: critically damped second-order tracking with natural frequency 2 sqrt(gain) (gain 300 -> 35 rad/s) and
  velocity feed-forward of the target, the feed-forward smoothed over the lookahead time: a lag of a few cycles on
  a smooth stream, more on a jerky one, like the real controller.
- force mode / stop: the joints follow the commanded TCP twist with a first-order lag (the joint servo bandwidth)
  and the UR5e joint speed limit.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
from scipy.linalg.lapack import dposv

from ...planning.ur5e import QD_MAX, shared_model

SERVO_OMEGA_PER_SQRT_GAIN = 2.0  # gain 300 -> 35 rad/s: at rest again ~0.1 s after the stream stops
TWIST_LAG_S = 0.008  # joint-servo lag of the actual TCP twist behind the force-mode command
STOP_TIME_S = 0.03  # deceleration time constant of servo_stop / force_mode_stop / protective stop
QD_LIMIT = float(np.min(QD_MAX))  # the UR5e limits are the same on every joint (180 deg/s)
JINV_REFRESH = 16  # cycles between Jacobian refreshes (the arm moves < 0.2 mrad meanwhile)
DLS_LAMBDA = 1e-3  # damped least squares near singularities
_DLS = DLS_LAMBDA**2 * np.eye(6)
# joint placements, then the one frame the simulator needs: cheaper than framesForwardKinematics + data.oMf[fid]
_fk = pin.forwardKinematics
_frame = pin.updateFramePlacement
_log3 = pin.log3


class Arm:
    def __init__(self, q0, tcp_offset_m: float = 0.20) -> None:
        self.ur = shared_model(float(tcp_offset_m))
        self.model = self.ur.model
        self.data = self.model.createData()
        self.fid = self.ur.tcp_id
        self.q = np.array(q0, dtype=float)
        self.qd = np.zeros(6)
        self._tw = [0.0] * 6  # actual TCP twist (base frame), force-mode tracking state
        self._servo_prev: np.ndarray | None = None
        self._servo_vff = np.zeros(6)
        self._jinv = np.eye(6)
        self._jinv_age = JINV_REFRESH
        self.pl = (0.0, 0.0, 0.0)  # TCP position, base frame, as floats
        self.Rl = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)  # TCP rotation, row-major floats
        self.update()

    # ---- kinematics ------------------------------------------------------------------------------------------
    def update(self) -> None:
        """Forward kinematics of the current q (pose of the TCP)."""
        _fk(self.model, self.data, self.q)
        M = _frame(self.model, self.data, self.fid)
        x, y, z = M.translation.tolist()
        self.pl = (x, y, z)
        R = self._rot = M.rotation
        (r0, r1, r2), (r3, r4, r5), (r6, r7, r8) = R.tolist()
        self.Rl = (r0, r1, r2, r3, r4, r5, r6, r7, r8)

    @property
    def p(self) -> np.ndarray:
        return np.array(self.pl)

    @property
    def R(self) -> np.ndarray:
        return np.array(self.Rl).reshape(3, 3)

    def pose(self) -> list[float]:
        """[x, y, z, rx, ry, rz] (rotation vector with angle in [0, pi], as the UR reports it)."""
        rx, ry, rz = _log3(self._rot).tolist()
        x, y, z = self.pl
        return [x, y, z, rx, ry, rz]

    def _refresh_jinv(self) -> None:
        J = pin.computeFrameJacobian(self.model, self.data, self.q, self.fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        # J^T (J J^T + damping)^-1 = ((J J^T + damping)^-1 J)^T: one Cholesky solve (LAPACK dposv), ~2.5x cheaper
        # than inv (its Python-side overhead dominates at 6x6); the damped matrix is positive definite
        _, x, info = dposv(J @ J.T + _DLS, J)
        self._jinv = x.T if info == 0 else np.linalg.solve(J @ J.T + _DLS, J).T
        self._jinv_age = 0

    def jacobian_condition(self) -> float:
        J = pin.computeFrameJacobian(self.model, self.data, self.q, self.fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        s = np.linalg.svd(J, compute_uv=False)
        return float(s[-1] / s[0])

    # ---- motion ----------------------------------------------------------------------------------------------
    def _integrate(self, qd: np.ndarray, dt: float) -> None:
        peak = max(map(abs, qd.tolist())) / QD_LIMIT
        if peak > 1.0:
            qd /= peak
        self.qd = qd
        self.q = self.q + qd * dt  # a new array: states handed out keep theirs
        self.update()

    def step_twist(self, twist_cmd, dt: float) -> None:
        """Follow a commanded TCP twist [v, w] (base frame, about the TCP), 6 floats."""
        a = dt / (TWIST_LAG_S + dt)
        t0, t1, t2, t3, t4, t5 = self._tw
        c0, c1, c2, c3, c4, c5 = twist_cmd
        tw = self._tw = [t0 + (c0 - t0) * a, t1 + (c1 - t1) * a, t2 + (c2 - t2) * a,
                         t3 + (c3 - t3) * a, t4 + (c4 - t4) * a, t5 + (c5 - t5) * a]
        if self._jinv_age >= JINV_REFRESH:
            self._refresh_jinv()
        self._jinv_age += 1
        self._integrate(self._jinv.dot(tw), dt)
        self._servo_prev = None

    def step_servo(self, q_target: np.ndarray, lookahead: float, gain: float, dt: float) -> None:
        if self._servo_prev is None:
            self._servo_prev = q_target.copy()
            self._servo_vff[:] = 0.0
        v_target = (q_target - self._servo_prev) / dt
        self._servo_prev = q_target.copy()
        a = dt / (max(lookahead, dt) * 0.5 + dt)
        self._servo_vff += (v_target - self._servo_vff) * a
        w = SERVO_OMEGA_PER_SQRT_GAIN * math.sqrt(max(gain, 1.0))
        acc = w * w * (q_target - self.q) + 2.0 * w * (self._servo_vff - self.qd)
        self._integrate(self.qd + acc * dt, dt)
        self._tw = [0.0] * 6

    def step_stop(self, dt: float) -> None:
        """Decelerate to rest and hold (servo_stop, force_mode_stop, protective stop, idle)."""
        if not self.qd.any():
            return
        qd = self.qd * math.exp(-dt / STOP_TIME_S)
        if float(np.max(np.abs(qd))) < 1e-7:
            qd = np.zeros(6)
        self._tw = [0.0] * 6
        self._servo_prev = None
        self._integrate(qd, dt)
