"""Delta-pose channels: the TCP position and orientation relative to where the action started."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation


def delta_position(tcp_pose: np.ndarray, frame: str = "tcp") -> np.ndarray:
    """``p(t) - p(0)`` (N, 3), in the base frame or in the TCP frame at the start (``frame="tcp"``).

    The paper uses the base frame. The start TCP frame (``R0^T (p - p0)``) makes dZ mean "along the tool axis"
    wherever the control sits in the cockpit, so one model serves panels of every orientation.
    """
    tcp_pose = np.asarray(tcp_pose, dtype=float)
    d = tcp_pose[:, 0:3] - tcp_pose[0, 0:3]
    if frame == "base":
        return d
    if frame != "tcp":
        raise ValueError(f"unknown delta frame {frame!r} (base | tcp)")
    R0 = Rotation.from_rotvec(tcp_pose[0, 3:6]).as_matrix()
    return d @ R0  # row-wise R0^T d


def delta_rotation(tcp_pose: np.ndarray) -> np.ndarray:
    """Rotation vector of ``R0^T R(t)`` (N, 3) [rad]: how far the tool has turned since the start, about the start
    TCP axes (dRz = about the tool axis: the angle a grasped knob was turned through).

    Taken from the rotation matrices, so the sign flips of a rotation vector near pi (the UR controller's and the
    ARTO files') do not show up as jumps; exact up to a turn of pi.
    """
    rot = Rotation.from_rotvec(np.asarray(tcp_pose, dtype=float)[:, 3:6])
    return (rot[0].inv() * rot).as_rotvec()
