"""Padding and trimming to a component type's fixed input length."""

from __future__ import annotations

import numpy as np


def fit_length(x: np.ndarray, target: int, noise_std: np.ndarray | float, rng: np.random.Generator) -> np.ndarray:
    """``x`` (N, C) cut to its first ``target`` samples, or padded at the end to ``target``.

    Padding repeats the last value of each channel plus white noise of that channel's ``noise_std`` (the paper:
    the std of raw minus filtered signal), so the padded tail looks like the sensor at rest, not like a flat line
    the network could learn to key on.
    """
    x = np.asarray(x, dtype=float)
    if x.ndim != 2:
        raise ValueError("fit_length expects (samples, channels)")
    n, c = x.shape
    if n >= target:
        return x[:target].copy()
    if n == 0:
        raise ValueError("cannot pad an empty recording")
    std = np.broadcast_to(np.asarray(noise_std, dtype=float), (c,))
    tail = x[-1] + rng.standard_normal((target - n, c)) * std
    return np.concatenate([x, tail], axis=0)


def residual_std(raw: np.ndarray, filtered: np.ndarray) -> np.ndarray:
    """Per-channel std of ``raw - filtered``: the noise level the padding reproduces."""
    return np.std(np.asarray(raw, float) - np.asarray(filtered, float), axis=0)
