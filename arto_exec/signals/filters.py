"""Low-pass filtering of the F/T channels (the paper: 2nd-order Butterworth, 30 Hz cut-off at 500 Hz)."""

from __future__ import annotations

import numpy as np
from scipy.signal import butter, sosfiltfilt

from ..recording import SAMPLE_RATE_HZ


def butter_lowpass(x: np.ndarray, cutoff_hz: float = 30.0, fs_hz: float = SAMPLE_RATE_HZ, order: int = 2,
                   axis: int = 0) -> np.ndarray:
    """Zero-phase Butterworth low-pass along ``axis``.

    Forward-backward (``sosfiltfilt``) so the filter does not shift the transient the isolation step looks for;
    the recording is complete when the validator runs, so a causal filter buys nothing.
    """
    x = np.asarray(x, dtype=float)
    if not 0 < cutoff_hz < fs_hz / 2:
        raise ValueError(f"cut-off {cutoff_hz} Hz must lie in (0, {fs_hz / 2}) Hz")
    sos = butter(order, cutoff_hz, btype="low", fs=fs_hz, output="sos")
    padlen = min(3 * (2 * len(sos) + 1), x.shape[axis] - 1)  # scipy's default, shortened for short inputs
    return sosfiltfilt(sos, x, axis=axis, padlen=max(padlen, 0))
