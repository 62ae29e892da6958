"""UR force mode as the controller behaves: an admittance on the compliant axes, pose hold on the others.

On each compliant axis of the task frame the TCP velocity obeys ``dv/dt = gain * K * (w_target - w_est) - C * v``
and is clipped at the axis' speed limit. ``C`` grows with ``forceModeSetDamping`` (0: the TCP keeps its speed, 1: it
stops at once), ``gain`` is ``forceModeSetGainScaling``. ``w_est`` is the controller's own view of the wrench the
tool applies: the F/T reading after a transport delay, scaled, and filtered in two parts: a fast one (the TCP
slows within tens of ms of touching) and a slow one. The slow part is what makes the loop overshoot and ring:
slowly (about 1 Hz) on a soft button spring, at a few Hz on stiff contact (a hard bottom, a lever at its stop), as
in the paper's Fig. 2a. Non-compliant axes hold the pose they had when they became
non-compliant. Force mode starts moving after a short start latency.

Calibration (real files in ``../shared/data/arto_real/``), at the default damping 0.005 and gain scaling 1:
- free-space speed per newton of wrench error, fitted to the TCP motion before contact: 1.65 mm/s/N
  (``BUTTON/ATC_5__Butt_2N_800_n10.csv``), 1.78 (``ATC_5__Butt_1N_800_n0.csv``), 1.20 (``AUTOBRAKE__Butt_10N``);
  acceleration time constant 0.006-0.08 s; start latency 0.155-0.166 s in the ATC_5 files, none in AUTOBRAKE;
- estimate gain: both real presses settle at 0.78x the command (ATC_5 2N: 1.56 N, AUTOBRAKE 10N: 7.6-7.8 N);
- estimate lag: the presses overshoot before settling (AUTOBRAKE peaks at 11.6 N 0.85 s after contact and rings
  near 1 Hz; ATC_5 keeps advancing at ~1 mm/s until 2.9 N, 1.5x its command); the real LDG pull-out rings at
  3.7 Hz against its stop (``LDG/LDG_DOWN__LDG_DownNEW_2500_n144.csv`` samples 1000-2350).
The rotational admittance and the damping map away from 0.005 are assumptions (no real data).
"""

from __future__ import annotations

import math

import numpy as np

from . import kernels as K

FREE_SPEED_PER_N = 1.5e-3  # m/s per N at the default damping
FREE_SPEED_PER_NM = 3.0  # rad/s per N m at the default damping (assumption)
DEFAULT_DAMPING = 0.005
C_MIN = 15.0  # 1/s at damping 0: a little dissipation remains (assumption)
C_SLOPE = 2000.0  # 1/s per unit damping: C(0.005) = 25/s (tau 0.04 s), C(1) = 2015/s (stops within a cycle)
HOLD_GAIN = 20.0  # 1/s: correction of drift on the non-compliant translational axes
CONTROL_DELAY_CYCLES = (3, 6)  # transport delay of the wrench into the controller, 6-12 ms (assumption)
ESTIMATE_LAG_S = (0.15, 0.3)  # slow low-pass of the controller's wrench estimate (fitted to the overshoots above)
ESTIMATE_FAST_S = 0.015  # ... and its fast part: the real TCP slows within ~50 ms of touching (ATC_5 2N, 0.92 s)
ESTIMATE_FAST_SHARE = (0.5, 0.65)  # share of the fast part
START_LATENCY_S = (0.0, 0.16)  # force mode starts moving after this (ATC_5: 0.16 s, AUTOBRAKE: none)


def damping_rate(damping: float) -> float:
    return C_MIN + C_SLOPE * float(damping)


def rotvec_matrix(rx: float, ry: float, rz: float) -> tuple[float, ...]:
    """Row-major rotation matrix of a rotation vector (Rodrigues), as 9 floats."""
    th = math.sqrt(rx * rx + ry * ry + rz * rz)
    if th < 1e-12:
        return (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)
    kx, ky, kz = rx / th, ry / th, rz / th
    c, s = math.cos(th), math.sin(th)
    v = 1.0 - c
    return (c + kx * kx * v, kx * ky * v - kz * s, kx * kz * v + ky * s,
            ky * kx * v + kz * s, c + ky * ky * v, ky * kz * v - kx * s,
            kz * kx * v - ky * s, kz * ky * v + kx * s, c + kz * kz * v)


class ForceMode:
    """One force-mode controller. The robot feeds it the commands and, each cycle, the wrench it measures; the law
    itself runs compiled (``kernels.force_twist``, called by ``Arm.force_cycle``) on the state arrays ``fs``
    (scalars) and ``fv`` (6-vectors)."""

    def __init__(self, rng: np.random.Generator | None = None, *, delay_cycles: int | None = None,
                 estimate_gain: float = 1.0, estimate_offset: np.ndarray | None = None,
                 estimate_lag_s: float | None = None, start_latency_s: float | None = None) -> None:
        if delay_cycles is None:
            delay_cycles = int(rng.integers(CONTROL_DELAY_CYCLES[0], CONTROL_DELAY_CYCLES[1] + 1)) if rng else 4
        self.delay_cycles = int(delay_cycles)
        if estimate_lag_s is None:
            estimate_lag_s = float(rng.uniform(*ESTIMATE_LAG_S)) if rng else float(np.mean(ESTIMATE_LAG_S))
        if start_latency_s is None:
            start_latency_s = float(rng.uniform(*START_LATENCY_S)) if rng else 0.0
        self.start_latency_s = float(start_latency_s)
        fast_share = float(rng.uniform(*ESTIMATE_FAST_SHARE)) if rng else float(np.mean(ESTIMATE_FAST_SHARE))
        fs = self.fs = np.zeros(K.FS_SIZE)
        fv = self.fv = np.zeros((K.FV_ROWS, 6))
        # the controller regulates on its own wrench estimate: F/T gain error and offset (force accuracy ~4 N)
        fs[K.FS_GAIN] = float(estimate_gain)
        fs[K.FS_FAST_SHARE] = fast_share
        fs[K.FS_LAG] = float(estimate_lag_s)
        fs[K.FS_SETTLED] = 1.0
        fs[K.FS_KF] = FREE_SPEED_PER_N * damping_rate(DEFAULT_DAMPING)
        fs[K.FS_KT] = FREE_SPEED_PER_NM * damping_rate(DEFAULT_DAMPING)
        fs[K.FS_DAMPING] = DEFAULT_DAMPING
        fs[K.FS_GAIN_SCALING] = 1.0
        fs[[K.FS_FAST_S, K.FS_C_MIN, K.FS_C_SLOPE, K.FS_HOLD_GAIN]] = (ESTIMATE_FAST_S, C_MIN, C_SLOPE, HOLD_GAIN)
        if estimate_offset is not None:
            fv[K.FV_OFFSET] = [float(v) for v in estimate_offset]
        # the wrench of the last delay_cycles + 1 cycles, oldest next (zeros: nothing was touched before)
        self.delay = np.zeros((self.delay_cycles + 1, 6))
        self.fR = np.eye(3)
        self.active = False
        self.force_cap: float | None = None  # fault: the controller delivers at most this force per axis
        self._frame_key: list | None = None
        self._sel: tuple | None = None  # the selection the hold reference was captured for
        self._wr: list | None = None
        self._lim: list | None = None

    # settings and facts, kept in the state array the kernel reads
    damping = property(lambda self: float(self.fs[K.FS_DAMPING]),
                       lambda self, v: self.fs.__setitem__(K.FS_DAMPING, float(v)))
    gain_scaling = property(lambda self: float(self.fs[K.FS_GAIN_SCALING]),
                            lambda self, v: self.fs.__setitem__(K.FS_GAIN_SCALING, float(v)))
    estimate_gain = property(lambda self: float(self.fs[K.FS_GAIN]))
    estimate_lag_s = property(lambda self: float(self.fs[K.FS_LAG]))
    fast_share = property(lambda self: float(self.fs[K.FS_FAST_SHARE]))
    estimate_offset = property(lambda self: self.fv[K.FV_OFFSET].tolist())

    # ---- commands --------------------------------------------------------------------------------------------
    def command(self, task_frame, selection, wrench, limits) -> None:
        key = list(task_frame)
        fv = self.fv
        if key != self._frame_key:
            self._frame_key = key
            fv[K.FV_REF_ORIGIN, 3:6] = [float(v) for v in key[:3]]
            self.fR = np.array(rotvec_matrix(*(float(v) for v in key[3:6]))).reshape(3, 3)
            self._sel = None  # recapture the hold reference in the new frame
        sel = tuple(selection)
        wrench = list(wrench)
        if self.force_cap is not None:
            cap = self.force_cap
            for i in range(3):
                if abs(wrench[i]) > cap:
                    wrench[i] = math.copysign(cap, wrench[i])
        if not self.active:
            fv[K.FV_V] = 0.0
            self._sel = None
            self.fs[K.FS_LATENCY_LEFT] = self.start_latency_s
        if sel != self._sel:  # the axes that turn non-compliant hold where they are at the next cycle
            self._sel = sel
            fv[K.FV_SELECTION] = [1.0 if v else 0.0 for v in sel]
            self.fs[K.FS_NEED_REF] = 1.0
        if wrench != self._wr:
            self._wr = wrench
            fv[K.FV_WRENCH] = wrench
        limits = list(limits)
        if limits != self._lim:
            self._lim = limits
            fv[K.FV_LIMITS] = limits
        self.active = True

    def stop(self) -> None:
        self.active = False
        self.fv[K.FV_V] = 0.0

    # ---- the control law -------------------------------------------------------------------------------------
    def describe(self) -> dict:
        return {"delay_cycles": self.delay_cycles, "estimate_gain": self.estimate_gain,
                "estimate_lag_s": self.estimate_lag_s, "estimate_fast_share": self.fast_share,
                "start_latency_s": self.start_latency_s,
                "estimate_offset": list(self.estimate_offset), "damping": self.damping,
                "gain_scaling": self.gain_scaling}
