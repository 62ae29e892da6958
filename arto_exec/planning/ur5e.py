"""The UR5e kinematic model, built as a URDF from its published DH parameters and loaded into Pinocchio.

This one model is shared by planning and by the simulator, so what is planned is what is simulated.
At q = 0 the flange is at (-0.8172, -0.2329, 0.0628) m in the UR base frame (checked by a test).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import pinocchio as pin

# UR5e DH (Universal Robots, "DH parameters for calculations of kinematics and dynamics")
DH_D = (0.1625, 0.0, 0.0, 0.1333, 0.0997, 0.0996)
DH_A = (0.0, -0.425, -0.3922, 0.0, 0.0, 0.0)
DH_ALPHA = (np.pi / 2, 0.0, 0.0, np.pi / 2, -np.pi / 2, 0.0)
LINK_MASS = (3.761, 8.058, 2.846, 1.37, 1.3, 0.365)
JOINT_NAMES = ("shoulder_pan", "shoulder_lift", "elbow", "wrist_1", "wrist_2", "wrist_3")
Q_MIN = np.array([-2 * np.pi, -2 * np.pi, -np.pi, -2 * np.pi, -2 * np.pi, -2 * np.pi])
Q_MAX = -Q_MIN
QD_MAX = np.deg2rad([180.0] * 6)  # UR5e joint speed limit
QDD_MAX = np.deg2rad([800.0] * 6)  # conservative; the controller allows more
QDDD_MAX = np.deg2rad([8000.0] * 6)
REACH_M = 0.85


def urdf(tcp_offset_m: float = 0.20) -> str:
    """URDF of the UR5e with a fixed ``flange`` and ``tcp`` frame (TCP ``tcp_offset_m`` along the flange z)."""
    links = ["base"] + [f"link{i + 1}" for i in range(6)] + ["flange", "tcp"]
    parts = ['<?xml version="1.0"?>', '<robot name="ur5e">']
    for i, name in enumerate(links):
        mass = LINK_MASS[i - 1] if 1 <= i <= 6 else 0.01
        parts.append(
            f'<link name="{name}"><inertial><mass value="{mass}"/><origin xyz="0 0 0"/>'
            f'<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>'
        )
    for i in range(6):
        if i == 0:
            xyz, rpy = (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
        else:  # the fixed part of DH row i-1 precedes joint i
            xyz, rpy = (DH_A[i - 1], 0.0, DH_D[i - 1]), (DH_ALPHA[i - 1], 0.0, 0.0)
        parts.append(
            f'<joint name="{JOINT_NAMES[i]}" type="revolute"><parent link="{links[i]}"/><child link="{links[i + 1]}"/>'
            f'<origin xyz="{xyz[0]} {xyz[1]} {xyz[2]}" rpy="{rpy[0]} {rpy[1]} {rpy[2]}"/><axis xyz="0 0 1"/>'
            f'<limit lower="{Q_MIN[i]}" upper="{Q_MAX[i]}" velocity="{QD_MAX[i]}" effort="150"/></joint>'
        )
    parts.append(
        f'<joint name="flange_joint" type="fixed"><parent link="link6"/><child link="flange"/>'
        f'<origin xyz="{DH_A[5]} 0 {DH_D[5]}" rpy="{DH_ALPHA[5]} 0 0"/></joint>'
    )
    parts.append(
        f'<joint name="tcp_joint" type="fixed"><parent link="flange"/><child link="tcp"/>'
        f'<origin xyz="0 0 {tcp_offset_m}" rpy="0 0 0"/></joint>'
    )
    parts.append("</robot>")
    return "\n".join(parts)


class UR5e:
    """Pinocchio model + data with the forward kinematics and Jacobian the planner and simulator need."""

    def __init__(self, tcp_offset_m: float = 0.20) -> None:
        self.tcp_offset_m = tcp_offset_m
        self.model = pin.buildModelFromXML(urdf(tcp_offset_m))
        self.data = self.model.createData()
        self.tcp_id = self.model.getFrameId("tcp")
        self.flange_id = self.model.getFrameId("flange")
        self.q_min = Q_MIN.copy()
        self.q_max = Q_MAX.copy()
        self._joint_origins = np.array([self.model.jointPlacements[j + 1].homogeneous for j in range(6)])
        self._tcp_in_joint6 = self.model.frames[self.tcp_id].placement.translation.copy()
        # Rz(q) = cos(q) E_c + sin(q) E_s + E_z, premultiplied by each joint's origin rotation
        E_c, E_s, E_z = np.diag([1.0, 1.0, 0.0]), np.array([[0.0, -1, 0], [1, 0, 0], [0, 0, 0]]), np.diag([0.0, 0, 1])
        O = self._joint_origins[:, :3, :3]
        self._rz_cos, self._rz_sin, self._rz_const = O @ E_c, O @ E_s, O @ E_z

    def fk(self, q, frame: str = "tcp") -> tuple[np.ndarray, np.ndarray]:
        """Position and rotation matrix of ``frame`` (``tcp`` or ``flange``) in the base frame."""
        fid = self.tcp_id if frame == "tcp" else self.model.getFrameId(frame)
        pin.framesForwardKinematics(self.model, self.data, np.asarray(q, float))
        M = self.data.oMf[fid]
        return M.translation.copy(), M.rotation.copy()

    def fk_pose(self, q) -> np.ndarray:
        p, R = self.fk(q)
        return np.concatenate([p, pin.log3(R)])

    def jacobian(self, q) -> np.ndarray:
        """6x6 TCP Jacobian, linear part first, expressed in the base frame (LOCAL_WORLD_ALIGNED)."""
        q = np.asarray(q, float)
        pin.computeJointJacobians(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)
        return pin.getFrameJacobian(self.model, self.data, self.tcp_id, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)

    def link_placements(self, q) -> list[pin.SE3]:
        """Placement of every joint frame (for collision geometry)."""
        pin.forwardKinematics(self.model, self.data, np.asarray(q, float))
        return [self.data.oMi[i] for i in range(1, self.model.njoints)]

    def joint_frames_batch(self, Q) -> np.ndarray:
        """Homogeneous placements (N, 7, 4, 4) of the universe and the six joint frames for configurations Q (N, 6).

        The same chain as the Pinocchio model (its joint placements, revolute about z), vectorized over N so that
        resolution and clearance bounds over a whole trajectory cost one numpy pass instead of N Python calls.
        """
        R, t = self.joint_rotations_translations(Q)
        out = np.zeros((len(R), 7, 4, 4))
        out[:, :, :3, :3] = R
        out[:, :, :3, 3] = t
        out[:, :, 3, 3] = 1.0
        return out

    def joint_rotations_translations(self, Q) -> tuple[np.ndarray, np.ndarray]:
        """Rotations (N, 7, 3, 3) and origins (N, 7, 3) of the universe and joint frames (see joint_frames_batch)."""
        Q = np.atleast_2d(np.asarray(Q, float))
        n = len(Q)
        c, s = np.cos(Q)[:, :, None, None], np.sin(Q)[:, :, None, None]
        local = c * self._rz_cos + s * self._rz_sin + self._rz_const  # (N, 6, 3, 3): origin rotation @ Rz(q)
        R = np.empty((n, 7, 3, 3))
        t = np.empty((n, 7, 3))
        R[:, 0] = np.eye(3)
        t[:, 0] = 0.0
        for j in range(6):
            t[:, j + 1] = R[:, j] @ self._joint_origins[j, :3, 3] + t[:, j]
            R[:, j + 1] = R[:, j] @ local[:, j]
        return R, t

    def tcp_positions_batch(self, Q) -> np.ndarray:
        """TCP positions (N, 3) for configurations Q (N, 6)."""
        R, t = self.joint_rotations_translations(Q)
        return R[:, 6] @ self._tcp_in_joint6 + t[:, 6]


@lru_cache(maxsize=8)
def shared_model(tcp_offset_m: float = 0.20) -> UR5e:
    """A cached model per TCP offset (models are read-only; each user needing data of its own makes a UR5e)."""
    return UR5e(tcp_offset_m)
