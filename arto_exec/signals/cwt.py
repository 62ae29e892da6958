"""Morlet CWT scaleograms (the paper: 128 scales, normalised) for the 2D branches."""

from __future__ import annotations

import numpy as np
import pywt


def band_scales(n_scales: int, band_hz: tuple[float, float], fs: float = 500.0, wavelet: str = "morl") -> np.ndarray:
    """``n_scales`` scales whose Morlet centre frequencies run geometrically from ``band_hz[1]`` down to
    ``band_hz[0]`` (row 0 = the highest frequency, as with scales 1..n)."""
    lo, hi = float(band_hz[0]), float(band_hz[1])
    if not 0.0 < lo < hi <= fs / 2:
        raise ValueError(f"CWT band {band_hz} Hz must satisfy 0 < low < high <= {fs / 2:g} Hz")
    return pywt.central_frequency(wavelet) * fs / np.geomspace(hi, lo, int(n_scales))


def scaleogram(x: np.ndarray, n_scales: int = 128, *, time_pool: int = 1, wavelet: str = "morl",
               band_hz: tuple[float, float] | None = None, fs: float = 500.0) -> np.ndarray:
    """|CWT| of the 1D signal ``x``, shape (n_scales, len(x) // time_pool), in [0, 1].

    Scales 1..n_scales by default (at 500 Hz: 406 Hz down to 3.2 Hz); with ``band_hz`` they cover that band
    instead. The validators use the band the 30 Hz filter leaves (1-30 Hz): scales 1..128 spend 13 of their 128 rows
    on what the filter keeps and none below 3 Hz, where a press, a throw or a lever's travel lives, and a 2D-CNN on
    them did not learn the button (F1 0.33). Normalised by its maximum (a flat signal gives zeros). ``time_pool``
    > 1 max-pools the time axis: the paper's 800..3000-column scaleograms do not fit a 2-core machine's training
    budget, and 30 Hz content needs no more than ~100 columns per second.
    """
    x = np.asarray(x, dtype=float)
    scales = np.arange(1, n_scales + 1) if band_hz is None else band_scales(n_scales, band_hz, fs, wavelet)
    coef, _ = pywt.cwt(x - x.mean(), scales, wavelet, method="fft")
    s = np.abs(coef)
    if time_pool > 1:
        cols = s.shape[1] // time_pool
        s = s[:, : cols * time_pool].reshape(n_scales, cols, time_pool).max(axis=2)
    peak = s.max()
    return s / peak if peak > 0 else s
