"""The 500 Hz recording of one actuation: what the validator sees and what the archive keeps.

Stored as ``.npz`` with the arrays ``t`` (N,), ``tcp_pose`` (N, 6), ``wrench`` (N, 6), ``q`` (N, 6) and the
metadata as a JSON string in the array ``meta`` (read back without pickle). The wrench is in the *base* frame, as
``getActualTCPForce`` reports it; turning it into the TCP frame is preprocessing (``arto_exec.signals``).
"""

from __future__ import annotations

import hashlib
import io
import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

SAMPLE_RATE_HZ = 500.0
PERIOD_S = 1.0 / SAMPLE_RATE_HZ


@dataclass
class Recording:
    t: np.ndarray  # (N,) seconds from the start of the actuation
    tcp_pose: np.ndarray  # (N, 6) x, y, z [m], rx, ry, rz [rotation vector], base frame
    wrench: np.ndarray  # (N, 6) Fx, Fy, Fz [N], Tx, Ty, Tz [N m], base-frame orientation
    q: np.ndarray  # (N, 6) joint positions [rad]; zeros where the source has none (ARTO CSV)
    meta: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        n = len(self.t)
        for name, shape in (("tcp_pose", 6), ("wrench", 6), ("q", 6)):
            arr = getattr(self, name)
            if arr.shape != (n, shape):
                raise ValueError(f"recording field {name} has shape {arr.shape}, expected ({n}, {shape})")

    def __len__(self) -> int:
        return len(self.t)

    @property
    def label(self) -> int | None:
        """Ground-truth class where known (simulated or labelled data), else None."""
        lab = self.meta.get("label")
        return None if lab is None else int(lab)

    def to_bytes(self) -> bytes:
        buf = io.BytesIO()
        np.savez_compressed(
            buf,
            t=np.asarray(self.t, dtype=np.float64),
            tcp_pose=np.asarray(self.tcp_pose, dtype=np.float64),
            wrench=np.asarray(self.wrench, dtype=np.float64),
            q=np.asarray(self.q, dtype=np.float64),
            meta=np.array(json.dumps(self.meta, sort_keys=True, default=_json_default)),
        )
        return buf.getvalue()

    def save(self, path: str | os.PathLike) -> str:
        """Write the recording durably (fsync) and return its sha256."""
        data = self.to_bytes()
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(path.name + ".part")
        with open(tmp, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
        return hashlib.sha256(data).hexdigest()

    @classmethod
    def load(cls, path: str | os.PathLike) -> "Recording":
        with np.load(path, allow_pickle=False) as z:
            meta = json.loads(str(z["meta"])) if "meta" in z.files else {}
            return cls(t=z["t"], tcp_pose=z["tcp_pose"], wrench=z["wrench"], q=z["q"], meta=meta)


def _json_default(obj: Any) -> Any:
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    raise TypeError(f"not JSON serialisable: {type(obj).__name__}")


class Recorder:
    """Collects samples during the 500 Hz loop into preallocated, growable buffers."""

    def __init__(self, capacity: int = 4096) -> None:
        self._n = 0
        self._buf = np.zeros((capacity, 19))  # t, pose(6), wrench(6), q(6)

    def add(self, t: float, tcp_pose, wrench, q) -> None:
        if self._n == len(self._buf):
            self._buf = np.concatenate([self._buf, np.zeros_like(self._buf)])
        row = self._buf[self._n]
        row[0] = t
        row[1:7] = tcp_pose
        row[7:13] = wrench
        row[13:19] = q
        self._n += 1

    def __len__(self) -> int:
        return self._n

    def last_wrench(self, k: int) -> np.ndarray:
        """The last k wrench samples (for safety checks that look at a short history)."""
        return self._buf[max(0, self._n - k) : self._n, 7:13]

    def to_recording(self, meta: dict[str, Any]) -> Recording:
        b = self._buf[: self._n]
        return Recording(
            t=b[:, 0].copy(), tcp_pose=b[:, 1:7].copy(), wrench=b[:, 7:13].copy(), q=b[:, 13:19].copy(), meta=meta
        )


def sha256_file(path: str | os.PathLike) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()
