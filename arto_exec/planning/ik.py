"""Inverse kinematics of the TCP pose: damped least squares from several seeds, every distinct solution returned.

The UR5e has up to eight solutions per pose (shoulder, elbow and wrist branches). Seeds are the current
configuration, the home pose and one seed per branch from the arm's closed-form decomposition (wrist centre ->
shoulder and wrist angles -> planar elbow), so no branch is missed; DLS then converges on the exact model (one or
two iterations from a branch seed). The caller picks the solution (nearest to where the arm is, away from singularities, free).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .ur5e import DH_A, DH_ALPHA, DH_D, UR5e

IK_TOL = 1e-14  # squared norm of the pose error (position m, rotation rad): 0.1 um, 6e-6 deg
IK_MAX_ITER = 60
IK_MAX_STEP_RAD = 0.6  # a Newton step larger than this is scaled down (keeps far seeds from jumping branches)
SINGULAR_SIGMA = 0.02  # smallest singular value of the TCP Jacobian below which a solution counts as singular
DISTINCT_RAD = 1e-3


@dataclass(frozen=True)
class IKSolution:
    q: np.ndarray
    sigma_min: float  # smallest singular value of the 6x6 TCP Jacobian: distance from a singularity

    @property
    def singular(self) -> bool:
        return self.sigma_min < SINGULAR_SIGMA


class IKSolver:
    """DLS IK on its own Pinocchio data (not thread-safe; one per planner)."""

    def __init__(self, model: UR5e, q_min: np.ndarray, q_max: np.ndarray) -> None:
        self.ur = model
        self.model = model.model
        self.data = model.model.createData()
        self.q_min = np.asarray(q_min, float)
        self.q_max = np.asarray(q_max, float)

    def _pose_error(self, q: np.ndarray, p: np.ndarray, R: np.ndarray) -> np.ndarray:
        pin.framesForwardKinematics(self.model, self.data, q)
        M = self.data.oMf[self.ur.tcp_id]
        return np.concatenate([p - M.translation, pin.log3(R @ M.rotation.T)])

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        return pin.computeFrameJacobian(self.model, self.data, q, self.ur.tcp_id,
                                        pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)

    def sigma_min(self, q: np.ndarray) -> float:
        return float(np.linalg.svd(self.jacobian(q), compute_uv=False)[-1])

    def refine(self, seed: np.ndarray, p: np.ndarray, R: np.ndarray, max_iter: int = IK_MAX_ITER) -> np.ndarray | None:
        """One DLS descent from ``seed``; None when it does not converge."""
        q = np.array(seed, float)
        eye = np.eye(6)
        for _ in range(max_iter):
            e = self._pose_error(q, p, R)
            err2 = float(e @ e)
            if err2 < IK_TOL:
                return q
            J = self.jacobian(q)
            # Damping grows with the error: Gauss-Newton near the solution, gradient-like far from it.
            lam2 = 1e-6 + min(err2, 1.0) * 1e-2
            dq = J.T @ np.linalg.solve(J @ J.T + lam2 * eye, e)
            step = np.max(np.abs(dq))
            if step > IK_MAX_STEP_RAD:
                dq *= IK_MAX_STEP_RAD / step
            q = q + dq
        return None

    def wrap_near(self, q: np.ndarray, ref: np.ndarray) -> np.ndarray | None:
        """The representative of q (angles mod 2 pi) nearest to ``ref`` within the joint limits, or None."""
        out = np.empty(6)
        for i in range(6):
            k = np.round((ref[i] - q[i]) / (2 * np.pi))
            cands = q[i] + 2 * np.pi * np.array([k - 1, k, k + 1])
            cands = cands[(cands >= self.q_min[i] - 1e-12) & (cands <= self.q_max[i] + 1e-12)]
            if len(cands) == 0:
                return None
            out[i] = cands[np.argmin(np.abs(cands - ref[i]))]
        return out

    def seeds(self, p: np.ndarray, R: np.ndarray, q_ref: np.ndarray, home: np.ndarray) -> list[np.ndarray]:
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = R, p - self.ur.tcp_offset_m * R[:, 2]  # flange pose
        return [np.asarray(q_ref, float), np.asarray(home, float)] + branch_seeds(T, q_ref)

    def solve(self, p: np.ndarray, R: np.ndarray, q_ref: np.ndarray,
              home: np.ndarray) -> tuple[list[IKSolution], list[np.ndarray]]:
        """Distinct solutions within the joint limits (nearest to ``q_ref`` first) and converged ones outside them."""
        p, R, q_ref = np.asarray(p, float), np.asarray(R, float), np.asarray(q_ref, float)
        found: list[IKSolution] = []
        outside: list[np.ndarray] = []
        for seed in self.seeds(p, R, q_ref, home):
            q = self.refine(seed, p, R)
            if q is None:
                continue
            qw = self.wrap_near(q, q_ref)
            if qw is None:
                outside.append(q)
                continue
            if any(np.max(np.abs(np.angle(np.exp(1j * (qw - s.q))))) < DISTINCT_RAD for s in found):
                continue
            found.append(IKSolution(qw, self.sigma_min(qw)))
        found.sort(key=lambda s: float(np.sum((s.q - q_ref) ** 2)))
        return found, outside


def _dh(i: int, theta: float) -> np.ndarray:
    ct, st = np.cos(theta), np.sin(theta)
    ca, sa = np.cos(DH_ALPHA[i]), np.sin(DH_ALPHA[i])
    return np.array([[ct, -st * ca, st * sa, DH_A[i] * ct], [st, ct * ca, -ct * sa, DH_A[i] * st],
                     [0.0, sa, ca, DH_D[i]], [0.0, 0.0, 0.0, 1.0]])


def branch_seeds(T06: np.ndarray, q_ref: np.ndarray) -> list[np.ndarray]:
    """One configuration per shoulder/wrist/elbow branch for the flange pose T06 (UR closed form, standard DH).

    Near-singular branches (wrist angle near 0) keep the reference wrist 3 angle; unreachable branches are left out.
    """
    d1, d4, d6 = DH_D[0], DH_D[3], DH_D[5]
    a2, a3 = DH_A[1], DH_A[2]
    p05 = T06[:3, 3] - d6 * T06[:3, 2]
    r = np.hypot(p05[0], p05[1])
    if r < abs(d4):
        return []
    out = []
    T60 = np.linalg.inv(T06)
    for sh in (1, -1):
        th1 = np.arctan2(p05[1], p05[0]) + sh * np.arccos(np.clip(d4 / r, -1, 1)) + np.pi / 2
        s1, c1 = np.sin(th1), np.cos(th1)
        c5 = (T06[0, 3] * s1 - T06[1, 3] * c1 - d4) / d6
        if abs(c5) > 1:
            continue
        for wr in (1, -1):
            th5 = wr * np.arccos(c5)
            s5 = np.sin(th5)
            if abs(s5) < 1e-6:
                th6 = float(q_ref[5])
            else:
                th6 = np.arctan2((-T60[1, 0] * s1 + T60[1, 1] * c1) / s5, (T60[0, 0] * s1 - T60[0, 1] * c1) / s5)
            T14 = np.linalg.inv(_dh(0, th1)) @ T06 @ np.linalg.inv(_dh(4, th5) @ _dh(5, th6))
            px, py = T14[0, 3], T14[1, 3]
            c3 = (px * px + py * py - a2 * a2 - a3 * a3) / (2 * a2 * a3)
            if abs(c3) > 1:
                continue
            for el in (1, -1):
                th3 = el * np.arccos(c3)
                th2 = np.arctan2(py, px) - np.arctan2(a3 * np.sin(th3), a2 + a3 * np.cos(th3))
                T34 = np.linalg.inv(_dh(1, th2) @ _dh(2, th3)) @ T14
                th4 = np.arctan2(T34[1, 0], T34[0, 0])
                out.append(np.array([th1, th2, th3, th4, th5, th6]))
    return out
