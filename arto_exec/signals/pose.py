"""Delta-pose channels: the TCP position relative to where the action started."""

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
