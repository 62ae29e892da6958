"""Is the Grad-CAM evidence where the action is? A check on the explanation, not on the class.

The event region of the model input is where its most active force/torque channel (largest deviation from its
starting value, relative to its noise) carries energy: first to last sample whose 100-sample energy reaches 12 % of its peak (the
lowest of the isolation thresholds). The check reports the share of heat-map mass inside it; a failure claimed
from mass that lies mostly outside (on the flat, at-rest part of the recording, which cannot show why an action
failed) is flagged.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..signals.transient import short_time_energy

EVENT_WINDOW = 100
EVENT_FRACTION = 0.12
MIN_MASS_INSIDE = 0.5


def event_region(x: np.ndarray, noise_std: np.ndarray | None = None) -> tuple[int, int] | None:
    """(start, stop) of the action in the input ``x`` (C, L), or None when no channel rises above its noise."""
    x = np.asarray(x, dtype=float)
    dev = np.abs(x - x[:, :25].mean(axis=1, keepdims=True)).max(axis=1)
    if noise_std is None:
        ch = int(np.argmax(dev))
    else:
        noise = np.asarray(noise_std, dtype=float)
        measured = noise > 0  # force/torque channels; delta pose has no sensor noise estimate
        snr = np.where(measured, dev / np.maximum(noise, 1e-12), -1.0)
        ch = int(np.argmax(snr)) if measured.any() else int(np.argmax(dev))
        if measured.any() and snr[ch] < 5:
            return None
    e = short_time_energy(x[ch], EVENT_WINDOW)
    if e.max() <= 0:
        return None
    above = np.flatnonzero(e >= EVENT_FRACTION * e.max())
    return int(above[0]), int(min(len(x[ch]), above[-1] + EVENT_WINDOW))


def check(time_map: np.ndarray, x: np.ndarray, noise_std: np.ndarray | None, predicted: int | None,
          success_classes: list[int]) -> dict[str, Any]:
    region = event_region(x, noise_std)
    total = float(np.sum(time_map))
    if region is None or total <= 0:
        mass = None
    else:
        mass = float(np.sum(time_map[region[0]:region[1]]) / total)
    plausible = mass is not None and mass >= MIN_MASS_INSIDE
    out: dict[str, Any] = {"event_region": list(region) if region else None, "mass_in_event": mass,
                           "plausible": plausible}
    if not plausible and predicted is not None and predicted not in success_classes:
        out["flag"] = ("failure cause claimed from a region that cannot show it: the heat map lies mostly "
                       "outside the action's force transient")
    elif not plausible:
        out["flag"] = "heat map lies mostly outside the action's force transient"
    return out
