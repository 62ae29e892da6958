"""Out-of-distribution checks: Mahalanobis distances to the training data.

Two views, both fitted on the training split and thresholded at a high quantile of the validation split:
- features: the network's penultimate features against class-conditional means with a shared covariance (Lee et
  al. 2018); a recording unlike any training class sits far from all of them;
- input summary: per channel mean, std, min and max of the scaled input against one Gaussian; this catches
  inputs the network's features happen to map near a class (pure noise, another component type's recording).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

SHRINKAGE = 0.05


def input_summary(X: np.ndarray) -> np.ndarray:
    """(n, C, L) -> (n, 4C): mean, std, min, max per channel."""
    return np.concatenate([X.mean(axis=2), X.std(axis=2), X.min(axis=2), X.max(axis=2)], axis=1)


def _precision(centered: np.ndarray) -> np.ndarray:
    d = centered.shape[1]
    cov = centered.T @ centered / max(len(centered) - 1, 1)
    # shrink towards the mean variance: a 16-dim covariance from a few hundred samples is otherwise ill-posed
    cov = (1 - SHRINKAGE) * cov + SHRINKAGE * (np.trace(cov) / d + 1e-9) * np.eye(d)
    return np.linalg.inv(cov)


@dataclass
class Mahalanobis:
    means: np.ndarray  # (K, d): one row per class (or a single row)
    precision: np.ndarray  # (d, d)

    @classmethod
    def fit(cls, Z: np.ndarray, labels: np.ndarray | None = None) -> "Mahalanobis":
        Z = np.asarray(Z, dtype=float)
        if labels is None:
            means = Z.mean(axis=0, keepdims=True)
            return cls(means, _precision(Z - means))
        ks = np.unique(labels)
        means = np.stack([Z[labels == k].mean(axis=0) for k in ks])
        centered = np.concatenate([Z[labels == k] - means[i] for i, k in enumerate(ks)])
        return cls(means, _precision(centered))

    def distance(self, Z: np.ndarray) -> np.ndarray:
        """Smallest Mahalanobis distance to any of the means, (n,)."""
        Z = np.atleast_2d(np.asarray(Z, dtype=float))
        diff = Z[:, None, :] - self.means[None]
        d2 = np.einsum("nkd,de,nke->nk", diff, self.precision, diff)
        return np.sqrt(np.maximum(d2.min(axis=1), 0.0))
