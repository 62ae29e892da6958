"""The simulator against the real UR5e recordings (ARTO_REAL_DATA): the same statistics, within stated tolerances.

Two real presses and four idle segments is all there is, so the tolerances are those of a calibration from few
samples: what they pin is the order of magnitude and the shape (noise level per channel, where its power sits,
the host clock, how a force-mode press overshoots, settles and rings), not the third digit.
"""

from __future__ import annotations

import glob
import os
from pathlib import Path

import numpy as np
import pytest

from arto_exec.arto_csv import read_arto_csv
from arto_exec.robot.sim import calibration as cal

NOISE_STD_REL = 0.25  # each channel's idle noise std within 25 %
BAND_ABS = 0.2  # share of the idle noise power in 0-5, 5-30, 30-100, 100-250 Hz within 0.2
DT_MEDIAN_MS = 0.015
DT_STD_FACTOR = 2.0
PLATEAU_ABS = 0.15  # settled press force / command
PEAK_ABS = 0.35  # peak press force / command
TRANSIENT_FACTOR = 2.5  # contact to peak
RING_FACTOR = 2.5  # dominant frequency of the press force (1-30 Hz)


@pytest.fixture(scope="module")
def real_folder() -> Path:
    env = os.environ.get("ARTO_REAL_DATA")
    if not env or not Path(env).is_dir():
        pytest.skip("ARTO_REAL_DATA is not set to the folder of real ARTO recordings (see ../shared/data/arto_real)")
    return Path(env)


@pytest.fixture(scope="module")
def real(real_folder):
    return {"idle": cal.real_idle(real_folder), "presses": cal.real_presses(real_folder),
            "timing": cal.pooled_timing([read_arto_csv(f).t for f in glob.glob(str(real_folder / "*" / "*.csv"))])}


@pytest.fixture(scope="module")
def sim():
    return {"idle": cal.sim_idle(), "presses": cal.sim_presses(), "timing": cal.sim_timing()}


def test_idle_noise_level_and_spectrum_per_channel(real, sim):
    for ch, r in real["idle"].items():
        s = sim["idle"][ch]
        assert s["std"] == pytest.approx(r["std"], rel=NOISE_STD_REL), ch
        assert np.max(np.abs(np.subtract(s["bands"], r["bands"]))) < BAND_ABS, (ch, s["bands"], r["bands"])


def test_sample_interval_and_jitter(real, sim):
    r, s = real["timing"], sim["timing"]
    assert abs(s["median_ms"] - r["median_ms"]) < DT_MEDIAN_MS
    assert r["std_ms"] / DT_STD_FACTOR < s["std_ms"] < r["std_ms"] * DT_STD_FACTOR
    assert s["p95_minus_median_ms"] > 0 > s["p5_minus_median_ms"]  # skewed like the real host loop


def test_button_press_plateau_overshoot_transient_and_ringing(real, sim):
    for name, r in real["presses"].items():
        s = sim["presses"][name]
        assert r["contact"] == s["contact"] == 1.0
        assert abs(s["plateau_ratio"] - r["plateau_ratio"]) < PLATEAU_ABS, (name, s, r)
        assert abs(s["peak_ratio"] - r["peak_ratio"]) < PEAK_ABS, (name, s, r)
        assert r["transient_s"] / TRANSIENT_FACTOR < s["transient_s"] < r["transient_s"] * TRANSIENT_FACTOR
        assert r["ring_hz"] / RING_FACTOR < s["ring_hz"] < r["ring_hz"] * RING_FACTOR


def test_press_force_sign_matches_the_real_convention(real_folder):
    """Pressing pushes the tool back: in both, the reaction along the tool axis (-z_tcp) is positive."""
    rec = cal.read_real(real_folder, "BUTTON/AUTOBRAKE__Butt_10N_1000_n82.csv")
    assert cal.press_force(rec).max() > 8.0
    sim_rec, _ = cal.simulate_press(*cal.SIM_PRESSES["BUTTON/AUTOBRAKE__Butt_10N_1000_n82.csv"], seed=0)
    assert cal.press_force(sim_rec).max() > 8.0
