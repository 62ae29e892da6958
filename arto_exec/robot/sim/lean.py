"""A supervisor with a cheap fast path for data generation: it proves "nothing to report" in a few float
operations and hands every other sample to ``arto_exec.robot.supervisor.Supervisor.check`` unchanged, so what trips
and how is exactly the real supervisor's behaviour (the 500 Hz check otherwise costs more than the physics).
"""

from __future__ import annotations

import math

import numpy as np

from ..protocol import SAFETY_NORMAL, SAFETY_REDUCED, RobotState
from ..supervisor import Supervisor


_NORMAL = (SAFETY_NORMAL, SAFETY_REDUCED)


class LeanSupervisor(Supervisor):
    def __init__(self, limits, what: str = "") -> None:
        super().__init__(limits, what)
        lim = self.limits
        self._fmax = float(lim.max_force_n)
        self._tmax = float(lim.max_torque_nm)
        self._edge_f = 0.98 * float(lim.force_range_n)
        self._edge_t = 0.98 * float(lim.torque_range_nm)
        self._wmin = [float(v) for v in lim.workspace_min]
        self._wmax = [float(v) for v in lim.workspace_max]
        self._dirty = False  # the saturation counters may be non-zero (set when the full check ran)

    def check(self, s: RobotState) -> None:
        if s.connected and s.program_running and s.safety_mode in _NORMAL:
            fx, fy, fz, tx, ty, tz = s.tcp_force.tolist()
            x, y, z, rx, ry, rz = s.tcp_pose.tolist()
            f = math.sqrt(fx * fx + fy * fy + fz * fz)
            t = math.sqrt(tx * tx + ty * ty + tz * tz)
            ef, et = self._edge_f, self._edge_t
            lo, hi = self._wmin, self._wmax
            if (f <= self._fmax and t <= self._tmax and math.isfinite(f + t + x + y + z + rx + ry + rz)
                    and -ef < fx < ef and -ef < fy < ef and -ef < fz < ef
                    and -et < tx < et and -et < ty < et and -et < tz < et
                    and lo[0] <= x <= hi[0] and lo[1] <= y <= hi[1] and lo[2] <= z <= hi[2]):
                # what Supervisor._check_saturation would do with no channel at the range edge
                self._prev = s.tcp_force
                if self._dirty:
                    self._flat = np.zeros(6, dtype=int)
                    self._dirty = False
                return
        self._dirty = True
        super().check(s)
