"""The simulated UR5e arm: the planner's Pinocchio model, joint tracking of servo targets, TCP twist tracking.

Tracking figures are modelled, not fitted (the real recordings hold force-mode actions only):
- ``servoJ``: critically damped second-order tracking with natural frequency 2 sqrt(gain) (gain 300 -> 35 rad/s) and
  velocity feed-forward of the target, the feed-forward smoothed over the lookahead time: a lag of a few cycles on
  a smooth stream, more on a jerky one, like the real controller.
- force mode / stop: the joints follow the commanded TCP twist with a first-order lag (the joint servo bandwidth)
  and the UR5e joint speed limit.

Kinematics run in ``kernels`` (compiled) on the joint placements and TCP frame read from the Pinocchio model, so
the arm is the planner's model; tests check them against Pinocchio.
"""

from __future__ import annotations

import math

import numpy as np

from ...planning.ur5e import QD_MAX, shared_model
from . import kernels as K

SERVO_OMEGA_PER_SQRT_GAIN = 2.0  # gain 300 -> 35 rad/s: at rest again ~0.1 s after the stream stops
TWIST_LAG_S = 0.008  # joint-servo lag of the actual TCP twist behind the force-mode command
STOP_TIME_S = 0.03  # deceleration time constant of servo_stop / force_mode_stop / protective stop
QD_LIMIT = float(np.min(QD_MAX))  # the UR5e limits are the same on every joint (180 deg/s)
JINV_REFRESH = 16  # cycles between Jacobian refreshes (the arm moves < 0.2 mrad meanwhile)
DLS_LAMBDA = 1e-3  # damped least squares near singularities
DLS_LAMBDA2 = DLS_LAMBDA**2
_force_cycle = K.force_cycle


def chain_parameters(ur) -> np.ndarray:
    """The kinematic chain as ``kernels.fk`` reads it (7 x 12): per joint its placement on the previous one, then
    the TCP frame on the last joint, each rotation (row-major) and translation, from the Pinocchio model; every
    joint must be a revolute joint about its local z (the UR5e's are)."""
    m = ur.model
    if m.njoints != 7 or any(m.joints[i].shortname() != "JointModelRZ" for i in range(1, 7)):
        raise ValueError("the simulated arm needs a 6-joint chain of z-revolute joints (a UR model)")
    frame = m.frames[ur.tcp_id]
    if frame.parentJoint != 6:
        raise ValueError("the TCP frame must be attached to the last joint")
    placements = [m.jointPlacements[i] for i in range(1, 7)] + [frame.placement]
    return np.array([np.concatenate([np.asarray(M.rotation).reshape(-1), np.asarray(M.translation)])
                     for M in placements], dtype=float)


class Arm:
    def __init__(self, q0, tcp_offset_m: float = 0.20) -> None:
        self.ur = shared_model(float(tcp_offset_m))
        self.model = self.ur.model
        self.fid = self.ur.tcp_id
        self.kin = chain_parameters(self.ur)
        self.q = np.array(q0, dtype=float)
        self.qd = np.zeros(6)
        # kernel state: actual TCP twist (base frame, the force-mode tracking state), damped Jacobian inverse,
        # joint axes and origins of the last forward kinematics
        self.st = np.zeros((K.ST_ROWS, 6))
        self.tw = self.st[K.ST_TW]
        self.par = np.zeros(K.PAR_SIZE)
        self.par[[K.PAR_JINV_AGE, K.PAR_LAG_S, K.PAR_QD_LIMIT, K.PAR_LAMBDA2, K.PAR_REFRESH]] = (
            JINV_REFRESH, TWIST_LAG_S, QD_LIMIT, DLS_LAMBDA2, JINV_REFRESH)
        self._servo_prev: np.ndarray | None = None
        self._servo_vff = np.zeros(6)
        self.out = np.zeros(K.OUT_SIZE)
        self.pl = (0.0, 0.0, 0.0)  # TCP position, base frame, as floats
        self.Rl = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)  # TCP rotation, row-major floats
        self.update()

    # ---- kinematics ------------------------------------------------------------------------------------------
    def update(self) -> None:
        """Forward kinematics of the current q (pose of the TCP)."""
        K.fk(self.q, self.kin, self.out, self.st[K.ST_JOINTS:])
        self.unpack()

    def unpack(self) -> None:
        """The kernels' output as Python floats (what the mechanisms and the state read)."""
        o = self.out.tolist()
        self.pl = (o[0], o[1], o[2])
        self.Rl = tuple(o[6:15])

    @property
    def p(self) -> np.ndarray:
        return np.array(self.pl)

    @property
    def R(self) -> np.ndarray:
        return np.array(self.Rl).reshape(3, 3)

    def pose_array(self) -> np.ndarray:
        """[x, y, z, rx, ry, rz] as a new (6,) array (rotation vector with angle in [0, pi], as the UR reports it)."""
        return self.out[:6].copy()

    # ---- motion ----------------------------------------------------------------------------------------------
    def _integrate(self, qd: np.ndarray, dt: float) -> None:
        q = self.q.copy()  # new arrays: states handed out keep theirs
        K.integrate(q, qd, dt, QD_LIMIT)
        self.q, self.qd = q, qd
        self.update()

    def force_cycle(self, fm, w_true: np.ndarray, dt: float) -> None:
        """One force-mode cycle: ``fm``'s control law on the measured wrench ((6,) array), then the twist, in one
        compiled call."""
        self.q = q = self.q.copy()
        self.qd = qd = np.empty(6)
        _force_cycle(fm.fs, fm.fv, fm.fR, fm.delay, w_true, q, qd, self.kin, self.st, self.out, self.par, dt)
        self.unpack()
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
        self.tw[:] = 0.0

    def step_stop(self, dt: float) -> None:
        """Decelerate to rest and hold (servo_stop, force_mode_stop, protective stop, idle)."""
        if not self.qd.any():
            return
        qd = self.qd * math.exp(-dt / STOP_TIME_S)
        if float(np.max(np.abs(qd))) < 1e-7:
            qd = np.zeros(6)
        self.tw[:] = 0.0
        self._servo_prev = None
        self._integrate(qd, dt)
