"""Energy-based isolation of the main transient (the paper, for buttons).

The short-time energy over a 300-sample window is thresholded at 38 %, 22 % and 12 % of its maximum; the first
index reaching each threshold is a candidate start. Selection (the paper's criteria): all three within 60 samples
-> the middle one; else the 38 % index if it lies more than 200 samples after the 12 % one (the earlier crossings are
then taken for disturbances); else the smallest (12 %). An 800-sample window from there is the isolated transient.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

ENERGY_WINDOW = 300
FRACTIONS = (0.38, 0.22, 0.12)
CLOSE_SAMPLES = 60
FAR_SAMPLES = 200
BASELINE_SAMPLES = 25


def short_time_energy(x: np.ndarray, window: int = ENERGY_WINDOW, *, baseline_samples: int = BASELINE_SAMPLES
                      ) -> np.ndarray:
    """Energy of the window starting at each sample: ``E[n] = sum_{k=n}^{n+w-1} (x[k] - b)^2``.

    ``b`` is the mean of the first ``baseline_samples`` (the sensor's offset at rest, which would otherwise put
    energy everywhere). Windows that would run past the end are shortened, so ``len(E) == len(x)``.
    """
    x = np.asarray(x, dtype=float)
    if len(x) == 0:
        return np.zeros(0)
    b = x[: max(1, baseline_samples)].mean() if baseline_samples else 0.0
    sq = np.concatenate([[0.0], np.cumsum((x - b) ** 2)])
    n = np.arange(len(x))
    return sq[np.minimum(n + window, len(x))] - sq[n]


def threshold_indices(energy: np.ndarray, fractions: tuple[float, ...] = FRACTIONS) -> list[int]:
    """First index where the energy reaches each fraction of its maximum (0 for a flat, zero-energy signal)."""
    energy = np.asarray(energy, dtype=float)
    peak = float(energy.max()) if len(energy) else 0.0
    if peak <= 0:
        return [0 for _ in fractions]
    return [int(np.argmax(energy >= f * peak)) for f in fractions]


def select_start(i38: int, i22: int, i12: int, *, close: int = CLOSE_SAMPLES, far: int = FAR_SAMPLES
                 ) -> tuple[int, str]:
    """The paper's selection criteria; returns the start index and which rule chose it."""
    idx = (i38, i22, i12)
    if max(idx) - min(idx) <= close:
        return sorted(idx)[1], "middle"
    if i38 - i12 > far:
        return i38, "38%"
    return min(idx), "smallest"


@dataclass(frozen=True)
class Transient:
    start: int
    stop: int  # exclusive
    rule: str  # "middle" | "38%" | "smallest"
    indices: tuple[int, int, int]  # (38 %, 22 %, 12 %) crossings


def isolate_transient(x: np.ndarray, length: int = 800, window: int = ENERGY_WINDOW) -> Transient:
    """The ``length``-sample window holding the main transient of ``x`` (clipped to the recording).

    A window that would run past the end is moved back so it still holds ``length`` samples where the recording
    has them; a recording shorter than ``length`` gives ``[0, len(x))`` (padding is the next step's job).
    """
    i38, i22, i12 = threshold_indices(short_time_energy(x, window))
    start, rule = select_start(i38, i22, i12)
    start = max(0, min(start, len(x) - length))
    return Transient(start, min(len(x), start + length), rule, (i38, i22, i12))
