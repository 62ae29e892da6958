"""The augmentations that keep a force signal's meaning: time dilation, translation, white noise.

Cropping, inversion, amplitude scaling and permutation are left out on purpose (the paper): they change what a
success looks like. All functions take (C, L) arrays and keep the length.
"""

from __future__ import annotations

import numpy as np


def time_dilate(x: np.ndarray, factor: float) -> np.ndarray:
    """Stretch (factor > 1) or compress (< 1) in time by linear interpolation, then cut or hold-pad to L."""
    x = np.asarray(x, dtype=float)
    L = x.shape[-1]
    src = np.arange(L) / factor  # output sample k shows input time k / factor
    idx = np.clip(src, 0, L - 1)
    return np.stack([np.interp(idx, np.arange(L), ch) for ch in x])


def translate(x: np.ndarray, shift: int) -> np.ndarray:
    """Shift by ``shift`` samples (positive = later), filling with the edge value the signal had."""
    x = np.asarray(x, dtype=float)
    shift = int(np.clip(shift, -(x.shape[-1] - 1), x.shape[-1] - 1))
    if shift == 0:
        return x.copy()
    out = np.empty_like(x)
    if shift > 0:
        out[:, shift:] = x[:, :-shift]
        out[:, :shift] = x[:, :1]
    else:
        out[:, :shift] = x[:, -shift:]
        out[:, shift:] = x[:, -1:]
    return out


def add_white_noise(x: np.ndarray, std: np.ndarray | float, rng: np.random.Generator) -> np.ndarray:
    """Gaussian noise with a per-channel std (C,) or a scalar."""
    x = np.asarray(x, dtype=float)
    std = np.broadcast_to(np.asarray(std, dtype=float), (x.shape[0],))
    return x + rng.standard_normal(x.shape) * std[:, None]


def augment(x: np.ndarray, rng: np.random.Generator, *, dilation: float = 0.1, shift: int = 50,
            noise_std: np.ndarray | float = 0.0) -> np.ndarray:
    """One random draw of the three: dilation factor in [1-d, 1+d], shift in [-shift, shift], noise."""
    y = time_dilate(x, float(rng.uniform(1 - dilation, 1 + dilation))) if dilation else x
    y = translate(y, int(rng.integers(-shift, shift + 1))) if shift else y
    return add_white_noise(y, noise_std, rng) if np.any(np.asarray(noise_std) > 0) else y
