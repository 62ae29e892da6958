"""Morlet CWT scaleograms (the paper: 128 scales, normalised) for the 2D branches."""

from __future__ import annotations

import numpy as np
import pywt


def scaleogram(x: np.ndarray, n_scales: int = 128, *, time_pool: int = 1, wavelet: str = "morl") -> np.ndarray:
    """|CWT| of the 1D signal ``x`` at scales 1..n_scales, shape (n_scales, len(x) // time_pool), in [0, 1].

    Normalised by its maximum (a flat signal gives zeros). ``time_pool`` > 1 max-pools the time axis: the paper's
    800..3000-column scaleograms do not fit a 2-core machine's training budget, and 30 Hz content needs no more
    than ~100 columns per second.
    """
    x = np.asarray(x, dtype=float)
    coef, _ = pywt.cwt(x - x.mean(), np.arange(1, n_scales + 1), wavelet, method="fft")
    s = np.abs(coef)
    if time_pool > 1:
        cols = s.shape[1] // time_pool
        s = s[:, : cols * time_pool].reshape(n_scales, cols, time_pool).max(axis=2)
    peak = s.max()
    return s / peak if peak > 0 else s
