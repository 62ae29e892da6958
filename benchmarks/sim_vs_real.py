"""The simulator against the real UR5e recordings, side by side as JSON; optionally the overlay figures.

  ARTO_REAL_DATA=../shared/data/arto_real .venv/bin/python benchmarks/sim_vs_real.py [--figures docs/figures]

Statistics (``arto_exec.robot.sim.calibration``): idle noise std and spectrum shares per channel, sample interval
and jitter, and for each real button press the same press simulated: peak and settled force (over the command),
contact-to-peak time, ringing frequency and level. ``tests/test_sim_vs_real.py`` pins them within tolerances.
"""

from __future__ import annotations

import argparse
import glob
import json
import os
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

from arto_exec.arto_csv import read_arto_csv  # noqa: E402
from arto_exec.robot.sim import calibration as cal  # noqa: E402

FLAP_REAL = "FLAP/0_1__FLAP_1400_n0.csv"
# The real FLAP file: 0 -> 1, 25 mm between gates (A320), the TCP rises ~13 mm and moves ~12 mm/s sideways
FLAP_SIM = {"positions": ["0", "1", "2", "3", "FULL"], "offsets_m": [0.0, 0.018, 0.036, 0.054, 0.072],
            "gate_force_n": 22.0, "lift_m": 0.012, "detent_force_n": 6.0, "friction_n": 3.0, "command_force_n": 34.0}


def rounded(x):
    if isinstance(x, dict):
        return {k: rounded(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [rounded(v) for v in x]
    return round(float(x), 4) if isinstance(x, (float, np.floating)) else x


def compare(folder: Path) -> dict:
    real_files = glob.glob(str(folder / "*" / "*.csv"))
    return rounded({
        "idle_noise": {"real": cal.real_idle(folder), "sim": cal.sim_idle(),
                       "bands_hz": [list(b) for b in cal.BANDS_HZ]},
        "timing": {"real": cal.pooled_timing([read_arto_csv(f).t for f in real_files]), "sim": cal.sim_timing()},
        "button_press": {"real": cal.real_presses(folder), "sim": cal.sim_presses()},
    })


def tcp_frame_force(rec) -> np.ndarray:
    from scipy.spatial.transform import Rotation

    R = Rotation.from_rotvec(rec.tcp_pose[0, 3:6]).as_matrix()
    return rec.wrench[:, :3] @ R


def sim_flap(seed: int = 0):
    from arto_exec.plugins import get_plugins
    from arto_exec.robot.sim.datagen import run_scene, scene_for
    from arto_exec.robot.sim.robot import SimRobot

    ct = get_plugins().component_types["flap"]
    sc = {"params": FLAP_SIM, "state": "0", "action": "set", "args": {"position": "1"}, "max_force_n": 60.0}
    scene = scene_for(ct, sc, np.random.default_rng(seed))
    return run_scene(ct, scene, SimRobot([scene.component], scene.q, rng=np.random.default_rng(seed + 1),
                                         tool=scene.tool))


def figures(folder: Path, out: Path) -> list[str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from scipy import signal

    out.mkdir(parents=True, exist_ok=True)
    b, a = signal.butter(2, 30.0 / 250.0)
    paths = []
    fig, axes = plt.subplots(1, 2, figsize=(12, 4))
    for ax, (name, (params, hold)) in zip(axes, cal.SIM_PRESSES.items()):
        real = cal.read_real(folder, name)
        cmd = cal.REAL_PRESSES[name]
        fr = cal.press_force(real)
        on = cal.contact_onset(fr, cmd)
        ax.plot(real.t - real.t[on], fr, "k", lw=1.5, label="real")
        for seed in range(3):
            rec, _ = cal.simulate_press(params, hold, seed)
            fs = cal.press_force(rec)
            k = cal.contact_onset(fs, cmd) or 0
            ax.plot(rec.t - rec.t[k], fs, lw=1, alpha=0.8, label=f"sim seed {seed}")
        ax.axhline(cmd, color="grey", ls=":", lw=1, label="commanded")
        ax.set_xlim(-0.6, 1.3)
        ax.set_title(f"{Path(name).name} ({cmd:g} N)")
        ax.set_xlabel("time from contact [s]")
        ax.set_ylabel("press force along the tool axis [N] (30 Hz)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    p = out / "sim_vs_real_button.png"
    fig.savefig(p, dpi=110)
    plt.close(fig)
    paths.append(str(p))

    real = cal.read_real(folder, FLAP_REAL)
    sim = sim_flap()
    fig, axes = plt.subplots(3, 1, figsize=(10, 7), sharex=True)
    for rec, style, label in ((real, "k", "real"), (sim, "C1", "sim")):
        f = signal.filtfilt(b, a, tcp_frame_force(rec), axis=0)
        d = (rec.tcp_pose[:, :3] - rec.tcp_pose[0, :3]) * 1e3
        for i, axis_name in enumerate("xyz"):
            axes[i].plot(rec.t, f[:, i], style, lw=1.2, label=f"{label} F{axis_name} (TCP frame)")
        axes[2].plot(rec.t, np.linalg.norm(d, axis=1), style, ls="--", lw=1, label=f"{label} |dP| [mm]")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="upper right")
    axes[0].set_title(f"FLAP 0 -> 1: {Path(FLAP_REAL).name} and the simulated lever")
    axes[2].set_xlabel("time [s]")
    fig.tight_layout()
    p = out / "sim_vs_real_flap.png"
    fig.savefig(p, dpi=110)
    plt.close(fig)
    paths.append(str(p))
    return paths


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--figures", metavar="DIR", help="also draw the overlay figures into DIR")
    args = ap.parse_args()
    env = os.environ.get("ARTO_REAL_DATA")
    if not env or not Path(env).is_dir():
        sys.exit("set ARTO_REAL_DATA to the folder of the real ARTO recordings (../shared/data/arto_real)")
    folder = Path(env)
    result = compare(folder)
    if args.figures:
        result["figures"] = figures(folder, Path(args.figures))
    print(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
