"""The statistics the simulator is calibrated on, computed the same way on real and simulated recordings.

Used by ``benchmarks/sim_vs_real.py`` (prints them side by side) and ``tests/test_sim_vs_real.py`` (pins them).
The real recordings are read from the folder named by ``ARTO_REAL_DATA`` (never copied into the project).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from scipy import signal

from ...recording import Recording

FS = 500.0
BANDS_HZ = ((0.0, 5.0), (5.0, 30.0), (30.0, 100.0), (100.0, 250.0))
CHANNELS = ("Fx", "Fy", "Fz", "Tx", "Ty", "Tz")

# Idle segments of the real files (force mode running, nothing touched): file -> (first, last) sample, channels
REAL_IDLE = {
    "BUTTON/ATC_5__Butt_1N_800_n0.csv": (50, 800, CHANNELS),
    "BUTTON/ATC_5__Butt_2N_800_n10.csv": (50, 420, CHANNELS),
    "BUTTON/AUTOBRAKE__Butt_10N_1000_n82.csv": (30, 240, CHANNELS),
    "LEVER/ANN_LT__Lever_-2N_800_n0.csv": (50, 500, CHANNELS[:3]),
}
# Real button presses: file -> commanded force [N]
REAL_PRESSES = {
    "BUTTON/ATC_5__Butt_2N_800_n10.csv": 2.0,
    "BUTTON/AUTOBRAKE__Butt_10N_1000_n82.csv": 10.0,
}


def read_real(folder: str | Path, name: str) -> Recording:
    from ...arto_csv import read_arto_csv

    return read_arto_csv(Path(folder) / name)


# ---- noise ------------------------------------------------------------------------------------------------------
def idle_noise(wrench: np.ndarray) -> dict[str, Any]:
    """Std and band shares of the (linearly detrended) noise, per channel."""
    x = signal.detrend(np.asarray(wrench, float), axis=0, type="linear")
    f, P = signal.welch(x, fs=FS, nperseg=min(128, len(x)), axis=0)
    out: dict[str, Any] = {"std": x.std(axis=0).tolist(), "bands": []}
    for ch in range(x.shape[1]):
        tot = float(P[:, ch].sum()) or 1.0
        out["bands"].append([float(P[(f >= lo) & (f < hi), ch].sum() / tot) for lo, hi in BANDS_HZ])
    return out


def pooled_noise(segments: list[tuple[np.ndarray, tuple[str, ...]]]) -> dict[str, Any]:
    """Per channel: mean std and mean band shares over the segments that have the channel."""
    acc: dict[str, list] = {c: [] for c in CHANNELS}
    for wrench, channels in segments:
        n = idle_noise(wrench)
        for c in channels:
            i = CHANNELS.index(c)
            acc[c].append((n["std"][i], n["bands"][i]))
    return {c: {"std": float(np.mean([a for a, _ in v])), "bands": np.mean([b for _, b in v], axis=0).tolist()}
            for c, v in acc.items() if v}


def real_idle(folder: str | Path) -> dict[str, Any]:
    segs = []
    for name, (a, b, chans) in REAL_IDLE.items():
        rec = read_real(folder, name)
        segs.append((rec.wrench[a:b], chans))
    return pooled_noise(segs)


# ---- timing -----------------------------------------------------------------------------------------------------
def timing(t: np.ndarray) -> dict[str, float]:
    dt = np.diff(np.asarray(t, float)) * 1e3
    med = float(np.median(dt))
    return {"median_ms": med, "std_ms": float(dt.std()), "p95_minus_median_ms": float(np.percentile(dt, 95) - med),
            "p5_minus_median_ms": float(np.percentile(dt, 5) - med)}


def pooled_timing(ts: list[np.ndarray]) -> dict[str, float]:
    stats = [timing(t) for t in ts]
    return {k: float(np.mean([s[k] for s in stats])) for k in stats[0]}


# ---- presses ----------------------------------------------------------------------------------------------------
def press_force(rec: Recording) -> np.ndarray:
    """The press force: the reaction along the tool axis (TCP -z), filtered at 30 Hz like the validators do."""
    from scipy.spatial.transform import Rotation

    R = Rotation.from_rotvec(rec.tcp_pose[0, 3:6]).as_matrix()
    f = -(rec.wrench[:, :3] @ R[:, 2])
    b, a = signal.butter(2, 30.0 / (FS / 2))
    return signal.filtfilt(b, a, f)


def press_stats(rec: Recording, command_n: float, end: int | None = None) -> dict[str, float]:
    """Contact onset, peak, plateau (last 0.25 s before ``end``), transient duration, ringing frequency."""
    f = press_force(rec)
    end = len(f) if end is None else int(end)
    onset = int(np.argmax(f[:end] > 0.25 * command_n)) if np.any(f[:end] > 0.25 * command_n) else None
    if onset is None:
        return {"contact": 0.0}
    k_peak = onset + int(np.argmax(f[onset:end]))
    plateau = float(f[max(onset, end - 125):end].mean())
    seg = signal.detrend(f[onset + 50:end]) if end - onset > 200 else np.zeros(8)
    if len(seg) >= 64:
        fr, P = signal.welch(seg, fs=FS, nperseg=min(len(seg), 512), nfft=4096)
        m = (fr >= 0.8) & (fr <= 30.0)
        freq = float(fr[m][np.argmax(P[m])])
    else:
        freq = float("nan")
    return {"contact": 1.0, "peak_ratio": float(f[k_peak] / command_n), "plateau_ratio": plateau / command_n,
            "transient_s": (k_peak - onset) / FS, "ring_hz": freq,
            "ring_rms_ratio": float(seg.std() / command_n)}


def real_presses(folder: str | Path) -> dict[str, dict[str, float]]:
    return {name: press_stats(read_real(folder, name), cmd) for name, cmd in REAL_PRESSES.items()}
