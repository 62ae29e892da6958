"""Base-frame wrench (as ``getActualTCPForce`` reports it) rotated into the TCP frame."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation


def wrench_to_tcp(wrench: np.ndarray, tcp_pose: np.ndarray, *, negate_fz: bool = True) -> np.ndarray:
    """``[F_tcp; T_tcp] = R^T [F_base; T_base]`` per sample, R from the TCP rotation vector of that sample.

    ``negate_fz`` follows the paper's code: the reaction force of a push along the tool axis reads negative in the
    TCP frame, negated so that pressing harder gives a larger Fz.
    """
    wrench = np.asarray(wrench, dtype=float)
    R = Rotation.from_rotvec(np.asarray(tcp_pose, dtype=float)[:, 3:6]).as_matrix()  # (N, 3, 3)
    f = np.einsum("nji,nj->ni", R, wrench[:, 0:3])  # R^T f
    t = np.einsum("nji,nj->ni", R, wrench[:, 3:6])
    if negate_fz:
        f[:, 2] = -f[:, 2]
    return np.concatenate([f, t], axis=1)
