"""The UR5e wrist F/T sensor and the RTDE sample clock, as the real ARTO recordings show them.

Every figure below was fitted to the public ARTO recordings in ``../shared/data/arto_real/`` (named by file; the
data themselves are not part of arto-exec) or is an assumption said to be one. Noise, drift and clock jitter are
drawn in blocks (vectorised) from the sensor's own generator; the per-cycle work (a row of the block plus the
mixed contact wrench) is one compiled call (``kernels.sensor_read``).

Sign convention (UR ``getActualTCPForce``): the reported wrench is what the environment exerts on the tool, in
base-frame orientation. In ``BUTTON/ATC_5__Butt_2N_800_n10.csv`` the tool z axis points along base -z
((-0.16, -0.02, -0.99)); pressing the button makes Force_Z rise to +3.1 N, i.e. the reaction of the button.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.signal import lfilter

from . import kernels as K

# ---- noise, per base-frame channel Fx, Fy, Fz [N], Tx, Ty, Tz [N m] ------------------------------------------------
# Detrended idle (pre-contact, force mode running) segments: BUTTON/ATC_5__Butt_1N_800_n0.csv [50:800],
# BUTTON/ATC_5__Butt_2N_800_n10.csv [50:420], BUTTON/AUTOBRAKE__Butt_10N_1000_n82.csv [30:240] and
# LEVER/ANN_LT__Lever_-2N_800_n0.csv [50:500] (forces only: its torques carry the action's trend).
# Model: white noise plus an AR(1) component; ``NOISE_AR_SHARE`` is the AR part's share of the variance and
# ``NOISE_AR_POLE`` its pole, fitted (least squares) to the mean autocorrelation at lags 1-20.
NOISE_STD = (0.154, 0.168, 0.172, 0.0044, 0.0066, 0.0052)
NOISE_AR_SHARE = (0.25, 0.42, 0.68, 0.30, 0.49, 0.44)
NOISE_AR_POLE = (0.835, 0.877, 0.908, 0.50, 0.845, 0.97)

# ---- clock ------------------------------------------------------------------------------------------------------
# Host-side sample interval: median 2.017-2.043 ms per file (AUTOBRAKE 2.017, the others 2.035-2.042), around it a
# narrow core (std 0.0065 ms), a one-sided tail (a third of the samples, exponential, mean 0.019 ms) and rare long
# intervals (0.4 %, mean 0.09 ms): this reproduces the pooled quantiles of all 8 files' intervals (relative to
# their median, ms: p5 -0.016, p25 -0.003, p75 +0.006, p95 +0.036, p99 +0.059) and the 0.015-0.02 ms std.
DT_MEDIAN_RANGE_S = (2.017e-3, 2.043e-3)
DT_CORE_STD_S = 0.0065e-3
DT_TAIL = (0.33, 0.019e-3)  # probability, mean
DT_LONG = (0.004, 0.09e-3)
# Share of samples that repeat the previous one exactly (the host read the same RTDE packet twice): 0.1-0.6 % of
# consecutive wrench rows are identical in the 8 real files.
REPEAT_PROB = 0.003

# ---- bias, drift, range, quantisation ------------------------------------------------------------------------------
# Assumptions (no real figure available): an unzeroed offset of a few N / tenths of N m that zero_ft_sensor removes,
# a random-walk drift far below the noise over one action, and a sensor-frame quantisation step below the noise that
# the rotation into the base frame hides (the real base-frame values show no step: smallest differences 1e-6 N).
# With the noise 8x the step, quantisation error is uniform, white and independent of the signal (Widrow's
# quantisation theorem), so it is applied as that additive noise (variance step^2 / 12) instead of rounding.
BIAS_STD = (2.0, 2.0, 2.0, 0.15, 0.15, 0.15)
DRIFT_STD_PER_SQRT_S = (0.02, 0.02, 0.02, 0.0008, 0.0008, 0.0008)
QUANT_STEP = (0.02, 0.02, 0.02, 0.0005, 0.0005, 0.0005)
# The rated range (50 N, 10 N m) is what the supervisor checks against; readings go on past it (56 N in
# LDG/LDG_DOWN__LDG_DownNEW_2500_n144.csv) up to a hard clip, assumed at twice the rating.
FORCE_RANGE_N = 50.0
TORQUE_RANGE_NM = 10.0
CLIP_FACTOR = 2.0
# Torque read at the TCP from a sensor 0.2 m away at the flange: a few per cent of cross-coupling become a torque of
# F * (5-20 mm). Fitted ratio |T|/|F| during the real presses: ATC_5 2N 0.017 m (Tx 0.05 N m at Fz 3 N),
# AUTOBRAKE 10N 0.010-0.014 m (0.1-0.15 N m at 11 N).
CROSSTALK_ARM_M = (0.004, 0.018)

BLOCK = 512
_CLIP_F = FORCE_RANGE_N * CLIP_FACTOR
_CLIP_T = TORQUE_RANGE_NM * CLIP_FACTOR
_CLIP = np.array([_CLIP_F] * 3 + [_CLIP_T] * 3)  # per channel


class Clock:
    """Sample intervals of the host loop (median + jitter), drawn in blocks."""

    def __init__(self, rng: np.random.Generator, median_s: float | None = None) -> None:
        self.rng = rng
        self.median_s = float(rng.uniform(*DT_MEDIAN_RANGE_S)) if median_s is None else float(median_s)
        self._dt: list[float] = []
        self._rep: list[bool] = []
        self._i = BLOCK

    def _refill(self) -> None:
        r = self.rng
        x = r.normal(0.0, DT_CORE_STD_S, BLOCK)
        x += np.where(r.random(BLOCK) < DT_TAIL[0], r.exponential(DT_TAIL[1], BLOCK), 0.0)
        x += np.where(r.random(BLOCK) < DT_LONG[0], r.exponential(DT_LONG[1], BLOCK), 0.0)
        # the tail moves the median up by ~0.003 ms; remove it so the median is the drawn one
        self._dt = (self.median_s - 0.003e-3 + x).tolist()
        self._rep = (r.random(BLOCK) < REPEAT_PROB).tolist()
        self._i = 0

    def next(self) -> tuple[float, bool]:
        """(interval [s], whether this sample repeats the previous one)."""
        if self._i >= BLOCK:
            self._refill()
        i = self._i
        self._i = i + 1
        return self._dt[i], self._rep[i]


class FTSensor:
    """Reported wrench = true contact wrench (base frame, on the tool) + crosstalk + bias - zero + drift + noise.

    Clipped at the sensor range. ``noise_scale`` is the domain-randomisation knob on the fitted noise level. Sensor
    faults (saturation, NaN) are switched on by the robot's fault schedule.
    """

    def __init__(self, rng: np.random.Generator, *, noise_scale: float = 1.0, crosstalk: bool = True) -> None:
        self.rng = rng
        self.noise_scale = float(noise_scale)
        std = np.asarray(NOISE_STD) * self.noise_scale
        share = np.asarray(NOISE_AR_SHARE)
        self._pole = np.asarray(NOISE_AR_POLE)
        self._white_std = std * np.sqrt(1.0 - share)
        # innovation std of the AR(1) part so its stationary variance is share * std^2
        self._ar_innov = std * np.sqrt(share) * np.sqrt(1.0 - self._pole**2)
        self._ar_state = rng.normal(0.0, 1.0, 6) * std * np.sqrt(share)
        self._quant_std = np.asarray(QUANT_STEP) / math.sqrt(12.0)
        self._drift_std = np.asarray(DRIFT_STD_PER_SQRT_S)
        self._drift = np.zeros(6)
        self.bias = rng.normal(0.0, 1.0, 6) * np.asarray(BIAS_STD)
        self.zero = np.zeros(6)
        # gain errors and force->torque crosstalk (see CROSSTALK_ARM_M), one 6x6 matrix applied to the true wrench
        m = np.eye(6)
        if crosstalk:
            m[:3, :3] += rng.normal(0.0, 0.02, (3, 3))
            m[3:, 3:] += rng.normal(0.0, 0.02, (3, 3))
            arm = rng.uniform(*CROSSTALK_ARM_M)
            c = rng.normal(0.0, 1.0, (3, 3))
            m[3:, :3] = c / np.linalg.norm(c) * arm * math.sqrt(3.0)
        self.mix = m
        self._block = np.zeros((BLOCK, 6))  # this block's noise rows plus the offset
        self._raw = np.zeros((BLOCK, 6))  # ... and without the offset
        self._set_offset()
        self._i = BLOCK
        self._dt = 0.002
        # sensor faults
        self.saturate_channel: int | None = None
        self.nan = False

    def _refill(self, dt: float) -> None:
        r = self.rng
        white = r.standard_normal((BLOCK, 6)) * self._white_std + r.standard_normal((BLOCK, 6)) * self._quant_std
        innov = r.standard_normal((BLOCK, 6)) * self._ar_innov
        ar = np.empty_like(innov)
        for ch in range(6):
            a = self._pole[ch]
            ar[:, ch], _ = lfilter([1.0], [1.0, -a], innov[:, ch], zi=[a * self._ar_state[ch]])
            self._ar_state[ch] = ar[-1, ch]
        drift = self._drift + np.cumsum(r.standard_normal((BLOCK, 6)) * self._drift_std * math.sqrt(dt), axis=0)
        self._drift = drift[-1].copy()
        self._raw = white + ar + drift
        self._block = self._raw + self._offset_arr
        self._i = 0

    def _set_offset(self) -> None:
        self._offset_arr = self.bias - self.zero
        self._block = self._raw + self._offset_arr

    def read_array(self, w: np.ndarray, dt: float) -> np.ndarray:
        """One reported sample (a new (6,) array) for the true contact wrench ``w`` ((6,) array, base frame)."""
        i = self._i
        if i >= BLOCK:
            self._refill(dt)
            i = 0
        self._i = i + 1
        out = np.empty(6)
        K.sensor_read(self._block, i, self.mix, w, _CLIP, out)
        if self.saturate_channel is not None:
            k = self.saturate_channel
            out[k] = math.copysign(FORCE_RANGE_N if k < 3 else TORQUE_RANGE_NM, out[k] if out[k] != 0 else 1.0)
        if self.nan:
            out[:] = math.nan
        return out

    def zero_now(self, true_wrench) -> None:
        """zeroFtSensor: the current reading becomes the zero, noise included (the real files start 0.1-0.4 N off
        zero right after zeroing, e.g. Force_Y 0.39-0.46 N in ATC_5__Butt_2N_800_n10.csv)."""
        if self._i >= BLOCK:
            self._refill(self._dt)
        self.zero = self.mix @ np.asarray(true_wrench, float) + self.bias + self._raw[self._i]
        self._set_offset()

    def describe(self) -> dict:
        return {"noise_scale": self.noise_scale, "bias": self.bias.tolist(),
                "crosstalk_arm_m": float(np.linalg.norm(self.mix[3:, :3]) / math.sqrt(3.0))}
