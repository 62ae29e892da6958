"""Small seeded synthetic recordings for the validator tests (no tests here; imported by test_learn*.py).

Not a simulator: two or three clearly different force shapes per class, enough to train a tiny model in seconds.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from arto_exec.recording import Recording

ROTVEC = np.array([np.pi, 0.0, 0.0])  # tool pointing down (-z of base)


def to_base(wrench_tcp: np.ndarray, rotvec: np.ndarray = ROTVEC) -> np.ndarray:
    """Inverse of the preprocessing rotation (with the paper's Fz negation undone)."""
    w = wrench_tcp.copy()
    w[:, 2] = -w[:, 2]
    R = Rotation.from_rotvec(rotvec).as_matrix()
    return np.concatenate([w[:, :3] @ R.T, w[:, 3:] @ R.T], axis=1)


def recording(fz: np.ndarray, dz: np.ndarray, rng: np.random.Generator, *, noise: float = 0.3,
              meta: dict | None = None, torque: np.ndarray | None = None) -> Recording:
    n = len(fz)
    w = np.zeros((n, 6))
    w[:, 2] = fz
    if torque is not None:
        w[:, 3:6] = torque
    w[:, :3] += rng.normal(0, noise, (n, 3))
    w[:, 3:] += rng.normal(0, noise * 0.01, (n, 3))
    R = Rotation.from_rotvec(ROTVEC).as_matrix()
    pose = np.zeros((n, 6))
    pose[:, :3] = np.array([0.3, 0.5, 0.2]) + np.outer(dz, R[:, 2])  # moves along the tool axis
    pose[:, 3:] = ROTVEC
    return Recording(t=np.arange(n) / 500.0, tcp_pose=pose, wrench=to_base(w), q=np.zeros((n, 6)),
                     meta=dict(meta or {}))


def button(label: int, rng: np.random.Generator, n: int = 900) -> Recording:
    """1 pressed: ramp, snap (force drop) at ~60 % of the stroke, bottom out, release. 0: hits the frame (stiff,
    no travel, no snap)."""
    t = np.arange(n)
    onset = int(rng.integers(150, 350))
    peak = float(rng.uniform(6, 10))
    ramp = np.clip((t - onset) / 150.0, 0, 1)
    release = np.clip((t - onset - 400) / 60.0, 0, 1)
    if label == 1:
        fz = peak * ramp * (1 - release)
        snap = (t > onset + 90) & (t < onset + 130)
        fz[snap] *= 0.45
        dz = 0.003 * np.clip((t - onset) / 130.0, 0, 1) * (1 - release)
    else:
        fz = peak * np.clip((t - onset) / 60.0, 0, 1) * (1 - release)
        dz = 0.0003 * np.clip((t - onset) / 60.0, 0, 1) * (1 - release)
    return recording(fz, dz, rng, meta={"component_type": "button", "label": label, "label_meaning": str(label)})


def data_set(make, labels: list[int], seed: int) -> list[Recording]:
    rng = np.random.default_rng(seed)
    return [make(k, rng) for k in labels]
