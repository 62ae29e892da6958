"""The evidence figure of a verdict: each model input channel over time with its branch's Grad-CAM heat map."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..recording import SAMPLE_RATE_HZ
from .gradcam import BranchCam

UNITS = {"F": "N", "T": "N m", "d": "m"}


def write_figure(path: Path, x: np.ndarray, channels: list[str], cams: list[BranchCam], title: str,
                 event: tuple[int, int] | None, gains: dict[str, float] | None = None) -> Path:
    """PNG at ``path``: one row per channel, the signal (physical units) over a heat map of the map of the branch
    that reads it (2D branches: their map projected on time). The event region is outlined."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    gains = gains or {}
    L = x.shape[1]
    t = np.arange(L) / SAMPLE_RATE_HZ
    maps: dict[int, np.ndarray] = {}
    for cam in cams:
        if cam.kind == "1d":
            for i in cam.inputs:
                maps[i] = np.maximum(maps.get(i, 0), cam.time_map)
    fig, axes = plt.subplots(len(channels), 1, figsize=(8, 1.3 * len(channels) + 0.6), sharex=True, squeeze=False)
    for i, (ax, name) in enumerate(zip(axes[:, 0], channels)):
        y = x[i] / gains.get(name, 1.0)
        lo, hi = float(y.min()), float(y.max())
        pad = 0.05 * (hi - lo) + 1e-9
        if i in maps:
            ax.imshow(maps[i][None, :], aspect="auto", cmap="jet", alpha=0.45, vmin=0, vmax=1,
                      extent=(t[0], t[-1], lo - pad, hi + pad))
        ax.plot(t, y, color="k", lw=0.8)
        ax.set_ylim(lo - pad, hi + pad)
        ax.set_xlim(t[0], t[-1])
        ax.set_ylabel(f"{name} [{UNITS.get(name[0], '')}]", fontsize=8)
        ax.tick_params(labelsize=7)
        if event:
            for b in event:
                ax.axvline(b / SAMPLE_RATE_HZ, color="w", lw=1.0, ls="--")
    axes[-1, 0].set_xlabel("time in the model input [s]", fontsize=8)
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path
