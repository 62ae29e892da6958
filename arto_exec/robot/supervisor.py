"""The safety supervisor, checked every 500 Hz cycle on every backend.

Any trip raises ``RobotFault``; the caller stops motion at once (force mode and servo), marks the step ERROR with
the reason, keeps the partial recording and never resumes motion by itself.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import RobotFault
from .protocol import SAFETY_NAMES, SAFETY_NORMAL, SAFETY_PROTECTIVE_STOP, SAFETY_REDUCED, RobotState

FT_FORCE_RANGE_N = 50.0  # UR5e F/T sensor range per axis
FT_TORQUE_RANGE_NM = 10.0
SATURATION_RUN = 5  # identical samples at the range edge that mean the sensor is clipping
SATURATION_EDGE = 0.98  # fraction of the range counted as "at the edge"
_NORMAL_MODES = (SAFETY_NORMAL, SAFETY_REDUCED)

PROTECTIVE_STOP_ADVICE = (
    "clear the cause (check the arm is free of the panel), wait 5 s (the controller refuses to unlock before), "
    "unlock the protective stop on the teach pendant, then re-run the procedure"
)


@dataclass
class Limits:
    max_force_n: float
    max_torque_nm: float
    workspace_min: np.ndarray
    workspace_max: np.ndarray
    force_range_n: float = FT_FORCE_RANGE_N
    torque_range_nm: float = FT_TORQUE_RANGE_NM


class Supervisor:
    def __init__(self, limits: Limits, what: str = "") -> None:
        self.limits = limits
        self.what = what  # e.g. the component id, for the messages
        self._prev: np.ndarray | None = None
        self._flat = np.zeros(6, dtype=int)
        self._dirty = False  # saturation counters may be non-zero
        # plain floats for the per-cycle fast path (numpy per-element work would cost more than the physics)
        self._fmax = float(limits.max_force_n)
        self._tmax = float(limits.max_torque_nm)
        self._edge_f = SATURATION_EDGE * float(limits.force_range_n)
        self._edge_t = SATURATION_EDGE * float(limits.torque_range_nm)
        self._wmin = [float(v) for v in limits.workspace_min]
        self._wmax = [float(v) for v in limits.workspace_max]

    def check(self, s: RobotState) -> None:
        """Raise RobotFault when the sample shows any reason to stop; otherwise return (a few float operations)."""
        if s.connected and s.program_running and s.safety_mode in _NORMAL_MODES:
            fx, fy, fz, tx, ty, tz = s.tcp_force.tolist()
            x, y, z, rx, ry, rz = s.tcp_pose.tolist()
            f = math.sqrt(fx * fx + fy * fy + fz * fz)
            t = math.sqrt(tx * tx + ty * ty + tz * tz)
            ef, et, lo, hi = self._edge_f, self._edge_t, self._wmin, self._wmax
            if (f <= self._fmax and t <= self._tmax and math.isfinite(f + t + x + y + z + rx + ry + rz)
                    and -ef < fx < ef and -ef < fy < ef and -ef < fz < ef
                    and -et < tx < et and -et < ty < et and -et < tz < et
                    and lo[0] <= x <= hi[0] and lo[1] <= y <= hi[1] and lo[2] <= z <= hi[2]):
                self._prev = s.tcp_force  # no channel at the range edge: the saturation runs restart
                if self._dirty:
                    self._flat = np.zeros(6, dtype=int)
                    self._dirty = False
                return
        self._dirty = True
        self._full_check(s)

    def _full_check(self, s: RobotState) -> None:
        if not s.connected:
            raise RobotFault("connection to the robot lost", code="connection_lost")
        if s.safety_mode not in _NORMAL_MODES:
            name = SAFETY_NAMES.get(s.safety_mode, f"safety mode {s.safety_mode}")
            advice = f"; {PROTECTIVE_STOP_ADVICE}" if s.safety_mode == SAFETY_PROTECTIVE_STOP else ""
            raise RobotFault(f"robot in {name}{advice}", code="safety_stop")
        if not s.program_running:
            raise RobotFault("robot program no longer running (stopped on the pendant or by the controller)",
                             code="program_stopped")
        w = np.asarray(s.tcp_force, dtype=float)
        if not np.all(np.isfinite(w)) or not np.all(np.isfinite(s.tcp_pose)):
            raise RobotFault("non-finite (NaN) sample from the F/T sensor or pose stream", code="nan_sample")
        # saturation first: a clipped channel also exceeds the force limit, and the operator must know which it was
        self._check_saturation(w)
        lim = self.limits
        f = float(np.linalg.norm(w[:3]))
        t = float(np.linalg.norm(w[3:]))
        on = f" on {self.what}" if self.what else ""
        if f > lim.max_force_n:
            raise RobotFault(f"force {f:.1f} N exceeds the limit {lim.max_force_n:g} N{on}", code="force_limit")
        if t > lim.max_torque_nm:
            raise RobotFault(f"torque {t:.2f} N m exceeds the limit {lim.max_torque_nm:g} N m{on}",
                             code="torque_limit")
        p = np.asarray(s.tcp_pose[:3])
        if np.any(p < lim.workspace_min) or np.any(p > lim.workspace_max):
            raise RobotFault(f"TCP at {np.round(p, 3).tolist()} left the cockpit workspace envelope",
                             code="workspace")

    def _check_saturation(self, w: np.ndarray) -> None:
        rng = np.array([self.limits.force_range_n] * 3 + [self.limits.torque_range_nm] * 3)
        edge = np.abs(w) >= SATURATION_EDGE * rng
        same = np.zeros(6, bool) if self._prev is None else np.abs(w - self._prev) < 1e-9
        self._flat = np.where(edge & same, self._flat + 1, 0)
        self._prev = w.copy()
        if np.any(self._flat >= SATURATION_RUN):
            axis = ["Fx", "Fy", "Fz", "Tx", "Ty", "Tz"][int(np.argmax(self._flat))]
            raise RobotFault(f"F/T sensor saturated on {axis}: the measurement cannot be trusted",
                             code="ft_saturation")
