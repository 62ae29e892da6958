"""Rotation vectors and poses (UR convention: [x, y, z, rx, ry, rz], rotation vector in radians)."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation


def rotvec_to_matrix(rv) -> np.ndarray:
    return Rotation.from_rotvec(np.asarray(rv, float)).as_matrix()


def matrix_to_rotvec(R) -> np.ndarray:
    return Rotation.from_matrix(np.asarray(R, float)).as_rotvec()


def pose_from_frame(p, R) -> np.ndarray:
    return np.concatenate([np.asarray(p, float), matrix_to_rotvec(R)])


def frame_from_pose(pose) -> tuple[np.ndarray, np.ndarray]:
    pose = np.asarray(pose, float)
    return pose[:3].copy(), rotvec_to_matrix(pose[3:6])
