"""Channel selection and branch grouping from training data, as the paper does it by hand.

PCA on per-recording channel summaries tells which channels carry the variance between recordings; max-energy
ranking tells which channels carry signal at all; the correlation matrix groups correlated channels into one
branch. ``arto-exec train --analyze`` prints the result; the plugin's ``validator`` dict stays the decision.
"""

from __future__ import annotations

from typing import Any

import numpy as np


def energy_ranking(X: np.ndarray, names: list[str]) -> list[tuple[str, float]]:
    """Channels by energy, as a share of the total: the mean-removed signal's power over its sample-to-sample
    (noise) power, so N, N m and m compare and a channel that only carries sensor noise ranks last."""
    Xc = X - X.mean(axis=2, keepdims=True)
    power = (Xc**2).mean(axis=(0, 2))
    noise = (np.diff(X, axis=2) ** 2).mean(axis=(0, 2)) / 2
    e = power / np.maximum(noise, 1e-30)
    e = e / e.sum() if e.sum() > 0 else e
    return sorted(zip(names, e.tolist()), key=lambda t: -t[1])


def pca_loadings(X: np.ndarray, names: list[str], components: int = 3) -> dict[str, Any]:
    """PCA of standardised per-recording channel traces (time-decimated): explained variance of the first
    components and each channel's share of them (sum of squared loadings weighted by explained variance)."""
    n, C, L = X.shape
    step = max(1, L // 100)
    Z = X[:, :, ::step]
    Z = (Z - Z.mean(axis=(0, 2), keepdims=True)) / np.maximum(Z.std(axis=(0, 2), keepdims=True), 1e-12)
    F = Z.reshape(n, -1)
    F = F - F.mean(axis=0)
    _, s, vt = np.linalg.svd(F, full_matrices=False)
    var = s**2 / max(np.sum(s**2), 1e-12)
    k = min(components, len(var))
    load = (vt[:k].reshape(k, C, -1) ** 2).sum(axis=2)  # (k, C)
    share = (var[:k, None] * load).sum(axis=0)
    share = share / share.sum() if share.sum() > 0 else share
    return {"explained_variance": var[:k].tolist(),
            "channel_share": sorted(zip(names, share.tolist()), key=lambda t: -t[1])}


def correlation_matrix(X: np.ndarray) -> np.ndarray:
    """Pearson correlation of the channels over all recordings and samples (C, C); constant channels get 0."""
    C = X.shape[1]
    flat = np.transpose(X, (1, 0, 2)).reshape(C, -1)
    std = flat.std(axis=1)
    ok = std > 1e-12
    corr = np.zeros((C, C))
    if ok.any():
        corr[np.ix_(ok, ok)] = np.corrcoef(flat[ok])
    np.fill_diagonal(corr, 1.0)
    return corr


def branch_groups(corr: np.ndarray, names: list[str], threshold: float = 0.6) -> list[list[str]]:
    """Single-linkage groups of channels whose |correlation| reaches ``threshold``, in channel order."""
    C = len(names)
    group = list(range(C))

    def root(i: int) -> int:
        while group[i] != i:
            i = group[i]
        return i

    for i in range(C):
        for j in range(i + 1, C):
            if abs(corr[i, j]) >= threshold:
                group[root(j)] = root(i)
    out: dict[int, list[str]] = {}
    for i in range(C):
        out.setdefault(root(i), []).append(names[i])
    return list(out.values())


def analyze(X: np.ndarray, names: list[str], *, keep_share: float = 0.95, corr_threshold: float = 0.6
            ) -> dict[str, Any]:
    """The proposal: channels covering ``keep_share`` of the energy, grouped into branches by correlation."""
    ranking = energy_ranking(X, names)
    keep, acc = [], 0.0
    for name, share in ranking:
        if acc >= keep_share:
            break
        keep.append(name)
        acc += share
    keep = [n for n in names if n in keep]
    idx = [names.index(n) for n in keep]
    corr = correlation_matrix(X)
    return {
        "energy_ranking": ranking,
        "pca": pca_loadings(X, names),
        "correlation": {"channels": list(names), "matrix": np.round(corr, 3).tolist()},
        "proposed_channels": keep,
        "proposed_branches": branch_groups(corr[np.ix_(idx, idx)], keep, corr_threshold),
    }
