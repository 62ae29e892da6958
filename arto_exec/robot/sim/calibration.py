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


def contact_onset(f: np.ndarray, command_n: float, end: int | None = None) -> int | None:
    """First sample of the filtered press force above a third of the command (at least 0.6 N, 3x the noise) that
    stays above for 50 ms."""
    end = len(f) if end is None else int(end)
    above = f[:end] > max(0.35 * command_n, 0.6)
    run = 0
    for i, a in enumerate(above):
        run = run + 1 if a else 0
        if run == 25:
            return i - 24
    return None


def press_stats(rec: Recording, command_n: float, end: int | None = None) -> dict[str, float]:
    """Contact onset, peak, plateau (last 0.25 s before ``end``), transient duration, ringing frequency."""
    f = press_force(rec)
    end = len(f) if end is None else int(end)
    onset = contact_onset(f, command_n, end)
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


# ---- the simulated side ----------------------------------------------------------------------------------------------
# Scenes that mirror the real files: a free push at 1 N (ATC_5 1N: nothing is touched), a 2 N press on a stiff,
# small ATC-like key (the real one snapped at 2.9 N under its 2 N command) and a 10 N press on an AUTOBRAKE-like
# key (6 N, latching, as in the demo cockpit).
SIM_PRESSES = {
    "BUTTON/ATC_5__Butt_2N_800_n10.csv": (
        {"travel_m": 0.002, "snap_at_m": 0.0008, "preload_fraction": 0.8, "actuation_force_n": 2.8,
         "snap_drop": 0.5, "latching": False, "cap_size_m": 0.012, "command_force_n": 2.0}, 0.7),
    "BUTTON/AUTOBRAKE__Butt_10N_1000_n82.csv": (
        {"travel_m": 0.004, "snap_at_m": 0.0025, "actuation_force_n": 6.0, "snap_drop": 0.35, "latching": True,
         "cap_size_m": 0.022, "command_force_n": 10.0}, 1.2),
}


def _free_push(seed: int, cycles: int = 800) -> Recording:
    from ...transforms import pose_from_frame
    from .datagen import random_arm
    from .robot import SimRobot

    rng = np.random.default_rng(seed)
    robot = SimRobot([], random_arm(rng), rng=rng)
    robot.zero_ft_sensor()
    p, R = robot.arm.p, robot.arm.R
    frame = list(pose_from_frame(p, np.column_stack([R[:, 0], -R[:, 1], -R[:, 2]])))
    rows = []
    for _ in range(cycles):
        robot.force_mode(frame, [0, 0, 1, 0, 0, 0], [0, 0, -1.0, 0, 0, 0], 2, [0.005, 0.005, 0.05, 0.1, 0.1, 0.1])
        robot.wait_period(robot.init_period())
        s = robot.state()
        rows.append(np.concatenate([[s.t], s.tcp_pose, s.tcp_force, s.q]))
    a = np.array(rows)
    return Recording(a[:, 0] - a[0, 0], a[:, 1:7], a[:, 7:13], a[:, 13:19])


def sim_idle(seeds=range(6)) -> dict[str, Any]:
    return pooled_noise([(_free_push(s).wrench[50:], CHANNELS) for s in seeds])


def sim_timing(seeds=range(6)) -> dict[str, float]:
    return pooled_timing([_free_push(s).t for s in seeds])


def simulate_press(params: dict, hold_s: float, seed: int) -> tuple[Recording, float]:
    from ...plugins import get_plugins
    from .datagen import run_scene, scene_for
    from .robot import SimRobot

    ct = get_plugins().component_types["button"]
    sc = {"params": dict(params), "state": "off", "action": "press", "args": {"hold_s": hold_s},
          "max_force_n": 40.0}
    rng = np.random.default_rng(seed)
    scene = scene_for(ct, sc, rng)
    robot = SimRobot([scene.component], scene.q, rng=np.random.default_rng(seed + 10_000), tool=scene.tool)
    rec = run_scene(ct, scene, robot)
    return rec, float(params["command_force_n"])


def sim_presses(seeds=range(10)) -> dict[str, dict[str, float]]:
    out = {}
    for name, (params, hold) in SIM_PRESSES.items():
        stats = []
        for s in seeds:
            rec, cmd = simulate_press(params, hold, s)
            stats.append(press_stats(rec, cmd, end=rec.meta["notes"].get("release_sample")))
        keys = [k for k in stats[0] if all(k in st for st in stats)]
        out[name] = {k: float(np.nanmean([st[k] for st in stats])) for k in keys}
    return out
