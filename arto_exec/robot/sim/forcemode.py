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
from collections import deque

import numpy as np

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


ZERO6 = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)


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


def _admit(v: float, k: float, target: float, estimate: float, den: float, limit: float) -> float:
    """One compliant axis, one step of dv/dt = k (w_target - w_est) - C v (linearly implicit), speed-limited."""
    v = (v + k * (target + estimate)) / den
    lim = abs(limit)
    return lim if v > lim else (-lim if v < -lim else v)


class ForceMode:
    """One force-mode controller. The robot feeds it the commands and, each cycle, the wrench it measures."""

    def __init__(self, rng: np.random.Generator | None = None, *, delay_cycles: int | None = None,
                 estimate_gain: float = 1.0, estimate_offset: np.ndarray | None = None,
                 estimate_lag_s: float | None = None, start_latency_s: float | None = None) -> None:
        if delay_cycles is None:
            delay_cycles = int(rng.integers(CONTROL_DELAY_CYCLES[0], CONTROL_DELAY_CYCLES[1] + 1)) if rng else 4
        self.delay_cycles = int(delay_cycles)
        if estimate_lag_s is None:
            estimate_lag_s = float(rng.uniform(*ESTIMATE_LAG_S)) if rng else float(np.mean(ESTIMATE_LAG_S))
        self.estimate_lag_s = float(estimate_lag_s)
        if start_latency_s is None:
            start_latency_s = float(rng.uniform(*START_LATENCY_S)) if rng else 0.0
        self.start_latency_s = float(start_latency_s)
        self._latency_left = 0.0
        self.fast_share = float(rng.uniform(*ESTIMATE_FAST_SHARE)) if rng else float(np.mean(ESTIMATE_FAST_SHARE))
        self._est = [0.0] * 6
        self._est_fast = [0.0] * 6
        self._settled = True
        self._kf = FREE_SPEED_PER_N * damping_rate(DEFAULT_DAMPING)
        self._kt = FREE_SPEED_PER_NM * damping_rate(DEFAULT_DAMPING)
        # the controller regulates on its own wrench estimate: F/T gain error and offset (force accuracy ~4 N)
        self.estimate_gain = float(estimate_gain)
        self.estimate_offset = [0.0] * 6 if estimate_offset is None else [float(v) for v in estimate_offset]
        self.damping = DEFAULT_DAMPING
        self.gain_scaling = 1.0
        self.active = False
        self.force_cap: float | None = None  # fault: the controller delivers at most this force per axis
        self._delay: deque = deque(maxlen=self.delay_cycles + 1)
        self._v = [0.0] * 6
        self._frame_key: list | None = None
        self._o = (0.0, 0.0, 0.0)
        self._R = rotvec_matrix(0.0, 0.0, 0.0)
        self._cmd = ((0,) * 6, [0.0] * 6, [0.0] * 6)  # the program's (selection, wrench, limits)
        self._eff_sel: tuple = (0,) * 6
        self._ref = [0.0] * 3

    # ---- commands --------------------------------------------------------------------------------------------
    def command(self, task_frame, selection, wrench, limits) -> None:
        key = list(task_frame)
        if key != self._frame_key:
            self._frame_key = key
            self._o = tuple(float(v) for v in key[:3])
            self._R = rotvec_matrix(*(float(v) for v in key[3:6]))
            self._eff_sel = None  # recapture the hold reference in the new frame
        sel = tuple(selection)
        wrench = list(wrench)
        if self.force_cap is not None:
            cap = self.force_cap
            for i in range(3):
                if abs(wrench[i]) > cap:
                    wrench[i] = math.copysign(cap, wrench[i])
        limits = list(limits)
        if not self.active:
            self._v = [0.0] * 6
            self._eff_sel = None
            self._latency_left = self.start_latency_s
        self._cmd = (sel, wrench, limits)
        self.active = True

    def stop(self) -> None:
        self.active = False
        self._v = [0.0] * 6

    # ---- the control law -------------------------------------------------------------------------------------
    def twist(self, p: tuple, w_true, dt: float) -> tuple:
        """Commanded TCP twist (base frame) for this cycle, from the wrench measured ``delay`` cycles ago.

        Written out per axis (no loops, no numpy): it runs every 2 ms cycle, and 6-vectors cost more in numpy."""
        delay = self._delay
        w0, w1, w2, w3, w4, w5 = w_true
        quiet = not (w0 or w1 or w2 or w3 or w4 or w5)
        if quiet and self._settled:
            fx = fy = fz = tx = ty = tz = 0.0  # nothing touched for a while: the estimate has decayed to zero
            delay.append(ZERO6)
        else:
            g = self.estimate_gain
            o0, o1, o2, o3, o4, o5 = self.estimate_offset
            delay.append((w0 * g + o0, w1 * g + o1, w2 * g + o2, w3 * g + o3, w4 * g + o4, w5 * g + o5))
            a = dt / (self.estimate_lag_s + dt)
            af = dt / (ESTIMATE_FAST_S + dt)
            d0, d1, d2, d3, d4, d5 = delay[0]
            e0, e1, e2, e3, e4, e5 = self._est
            f0, f1, f2, f3, f4, f5 = self._est_fast
            est = [e0 + (d0 - e0) * a, e1 + (d1 - e1) * a, e2 + (d2 - e2) * a,
                   e3 + (d3 - e3) * a, e4 + (d4 - e4) * a, e5 + (d5 - e5) * a]
            fast = [f0 + (d0 - f0) * af, f1 + (d1 - f1) * af, f2 + (d2 - f2) * af,
                    f3 + (d3 - f3) * af, f4 + (d4 - f4) * af, f5 + (d5 - f5) * af]
            sh = self.fast_share
            se = 1.0 - sh
            e0, e1, e2, e3, e4, e5 = est
            f0, f1, f2, f3, f4, f5 = fast
            fx, fy, fz = sh * f0 + se * e0, sh * f1 + se * e1, sh * f2 + se * e2
            tx, ty, tz = sh * f3 + se * e3, sh * f4 + se * e4, sh * f5 + se * e5
            self._settled = quiet and max(map(abs, est)) < 1e-6 and max(map(abs, fast)) < 1e-6
            if self._settled:
                est = [0.0] * 6
                fast = [0.0] * 6
            self._est, self._est_fast = est, fast
        R0, R1, R2, R3, R4, R5, R6, R7, R8 = self._R
        ox, oy, oz = self._o
        px, py, pz = p
        dx, dy, dz = px - ox, py - oy, pz - oz
        sel, wr, lim = self._cmd
        s0, s1, s2, s3, s4, s5 = sel
        if sel != self._eff_sel:
            # the axes that turn non-compliant hold where they are now (task-frame coordinates, R^T * base)
            self._ref = [R0 * dx + R3 * dy + R6 * dz, R1 * dx + R4 * dy + R7 * dz, R2 * dx + R5 * dy + R8 * dz]
            self._eff_sel = sel
        if self._latency_left > 0.0:
            self._latency_left -= dt
            self._v = [0.0] * 6
            return ZERO6
        v0, v1, v2 = self._v[:3]
        den = 1.0 + dt * damping_rate(self.damping)
        # the applied wrench is minus the reaction the sensor reports (task-frame axes): w_target - w_est = wr + est
        if s0 or s1 or s2:
            kf = self._kf * self.gain_scaling * dt
            if s0:
                v0 = _admit(v0, kf, wr[0], R0 * fx + R3 * fy + R6 * fz, den, lim[0])
            if s1:
                v1 = _admit(v1, kf, wr[1], R1 * fx + R4 * fy + R7 * fz, den, lim[1])
            if s2:
                v2 = _admit(v2, kf, wr[2], R2 * fx + R5 * fy + R8 * fz, den, lim[2])
        if not (s0 and s1 and s2):
            r0, r1, r2 = self._ref
            if not s0:
                v0 = HOLD_GAIN * (r0 - (R0 * dx + R3 * dy + R6 * dz))
            if not s1:
                v1 = HOLD_GAIN * (r1 - (R1 * dx + R4 * dy + R7 * dz))
            if not s2:
                v2 = HOLD_GAIN * (r2 - (R2 * dx + R5 * dy + R8 * dz))
        v3 = v4 = v5 = 0.0  # non-compliant rotation axes hold
        if s3 or s4 or s5:
            # torque about the task origin: T + (p - o) x F
            tx += dy * fz - dz * fy
            ty += dz * fx - dx * fz
            tz += dx * fy - dy * fx
            kt = self._kt * self.gain_scaling * dt
            v3o, v4o, v5o = self._v[3:]
            if s3:
                v3 = _admit(v3o, kt, wr[3], R0 * tx + R3 * ty + R6 * tz, den, lim[3])
            if s4:
                v4 = _admit(v4o, kt, wr[4], R1 * tx + R4 * ty + R7 * tz, den, lim[4])
            if s5:
                v5 = _admit(v5o, kt, wr[5], R2 * tx + R5 * ty + R8 * tz, den, lim[5])
        self._v = [v0, v1, v2, v3, v4, v5]
        return (R0 * v0 + R1 * v1 + R2 * v2, R3 * v0 + R4 * v1 + R5 * v2, R6 * v0 + R7 * v1 + R8 * v2,
                R0 * v3 + R1 * v4 + R2 * v5, R3 * v3 + R4 * v4 + R5 * v5, R6 * v3 + R7 * v4 + R8 * v5)

    def describe(self) -> dict:
        return {"delay_cycles": self.delay_cycles, "estimate_gain": self.estimate_gain,
                "estimate_lag_s": self.estimate_lag_s, "estimate_fast_share": self.fast_share,
                "start_latency_s": self.start_latency_s,
                "estimate_offset": list(self.estimate_offset), "damping": self.damping,
                "gain_scaling": self.gain_scaling}
