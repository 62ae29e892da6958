"""Per-channel standard scaling, fitted on the training split only and stored with the model."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class StandardScaler:
    mean: np.ndarray  # (C,)
    std: np.ndarray  # (C,)

    @classmethod
    def fit(cls, X: np.ndarray) -> "StandardScaler":
        """``X`` (n, C, L): statistics over recordings and time, per channel. A constant channel gets std 1."""
        X = np.asarray(X, dtype=float)
        mean = X.mean(axis=(0, 2))
        std = X.std(axis=(0, 2))
        return cls(mean, np.where(std > 1e-12, std, 1.0))

    @classmethod
    def identity(cls, channels: int) -> "StandardScaler":
        return cls(np.zeros(channels), np.ones(channels))

    def transform(self, X: np.ndarray) -> np.ndarray:
        """(C, L) or (n, C, L)."""
        return (np.asarray(X, dtype=float) - self.mean[:, None]) / self.std[:, None]

    def to_dict(self) -> dict:
        return {"mean": self.mean.tolist(), "std": self.std.tolist()}

    @classmethod
    def from_dict(cls, d: dict) -> "StandardScaler":
        return cls(np.asarray(d["mean"], float), np.asarray(d["std"], float))
