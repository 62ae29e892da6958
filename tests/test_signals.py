"""Each preprocessing step against hand-computed cases."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from arto_exec.recording import Recording
from arto_exec.signals import analysis
from arto_exec.signals.augment import add_white_noise, time_dilate, translate
from arto_exec.signals.cwt import band_scales, scaleogram
from arto_exec.signals.filters import butter_lowpass
from arto_exec.signals.frames import wrench_to_tcp
from arto_exec.signals.length import fit_length, residual_std
from arto_exec.signals.pipeline import PreprocessConfig, UnusableRecording, preprocess
from arto_exec.signals.pose import delta_position, delta_rotation
from arto_exec.signals.scaling import StandardScaler
from arto_exec.signals.transient import (isolate_transient, select_start, short_time_energy,
                                          threshold_indices)


# ---- frames ------------------------------------------------------------------------------------------------------
def test_wrench_rotation_identity_only_negates_fz():
    w = np.array([[1.0, 2.0, 3.0, 0.1, 0.2, 0.3]])
    out = wrench_to_tcp(w, np.zeros((1, 6)))
    assert out.tolist() == [[1.0, 2.0, -3.0, 0.1, 0.2, 0.3]]
    assert wrench_to_tcp(w, np.zeros((1, 6)), negate_fz=False).tolist() == w.tolist()


def test_wrench_rotation_uses_transpose_of_each_samples_rotation():
    # sample 0: TCP turned +90 deg about base z: base +x is TCP -y. sample 1: pi about x (tool pointing down).
    pose = np.array([[0, 0, 0, 0, 0, np.pi / 2], [0, 0, 0, np.pi, 0, 0]], dtype=float)
    w = np.array([[1.0, 0, 0, 0, 0, 0.5], [0, 0, -5.0, 0.2, 0, 0]])
    out = wrench_to_tcp(w, pose, negate_fz=False)
    np.testing.assert_allclose(out[0], [0, -1, 0, 0, 0, 0.5], atol=1e-12)
    np.testing.assert_allclose(out[1], [0, 0, 5, 0.2, 0, 0], atol=1e-12)
    # the paper's sign: a push that reads +5 N along the TCP z becomes -5
    assert wrench_to_tcp(w, pose)[1, 2] == pytest.approx(-5.0)


# ---- filter ------------------------------------------------------------------------------------------------------
def test_butterworth_passes_dc_and_slow_signals_and_removes_100hz():
    t = np.arange(2000) / 500.0
    np.testing.assert_allclose(butter_lowpass(np.full(2000, 3.0)), 3.0, atol=1e-9)
    slow = np.sin(2 * np.pi * 5 * t)
    fast = np.sin(2 * np.pi * 100 * t)
    mid = slice(300, 1700)  # away from the edges
    # digital Butterworth (bilinear): |H(f)|^2 = 1 / (1 + (tan(pi f/fs) / tan(pi fc/fs))^4); forward-backward
    # applies it twice, so the amplitude gain is |H|^2. 5 Hz: 0.99926.
    assert np.ptp(butter_lowpass(slow)[mid]) / 2 == pytest.approx(0.99926, abs=2e-3)
    # 100 Hz: tan(0.2 pi) / tan(0.06 pi) = 3.808 -> |H|^2 = 0.00473; 5 samples a period peak at sin(72 deg) = 0.951
    assert np.ptp(butter_lowpass(fast)[mid]) / 2 == pytest.approx(0.00473 * 0.951, rel=0.03)


def test_butterworth_filters_each_column_and_rejects_bad_cutoff():
    x = np.stack([np.zeros(100), np.ones(100)], axis=1)
    np.testing.assert_allclose(butter_lowpass(x), x, atol=1e-9)
    with pytest.raises(ValueError, match="cut-off"):
        butter_lowpass(x, cutoff_hz=300)


# ---- transient isolation -----------------------------------------------------------------------------------------
def test_short_time_energy_hand_computed():
    x = np.array([1.0, 1.0, 3.0, 1.0, 2.0])  # baseline of the first 2 samples = 1 -> deviations 0 0 2 0 1
    e = short_time_energy(x, window=2, baseline_samples=2)
    assert e.tolist() == [0.0, 4.0, 4.0, 1.0, 1.0]  # the last window is shortened
    assert short_time_energy(x, window=3, baseline_samples=0).tolist() == [11.0, 11.0, 14.0, 5.0, 4.0]


def test_threshold_indices_are_first_crossings():
    e = np.array([0, 1, 2, 13, 23, 40, 100, 50.0])
    assert threshold_indices(e) == [5, 4, 3]  # 38, 22, 12 % of 100
    assert threshold_indices(np.zeros(5)) == [0, 0, 0]


@pytest.mark.parametrize("indices, expected", [
    ((100, 90, 70), (90, "middle")),  # all within 60 -> the middle one
    ((160, 130, 100), (130, "middle")),  # exactly 60 apart still counts as close
    ((500, 250, 100), (500, "38%")),  # 38 % index more than 200 after the 12 % one
    ((301, 200, 100), (301, "38%")),
    ((300, 200, 100), (100, "smallest")),  # 200 is not more than 200
    ((250, 120, 100), (100, "smallest")),
])
def test_selection_criteria_every_branch(indices, expected):
    assert select_start(*indices) == expected


def test_isolate_transient_window_and_end_clipping():
    x = np.zeros(3000)
    x[1000:1100] = 5.0  # one pulse: all three crossings within 60 samples -> middle
    tr = isolate_transient(x, 800, window=300)
    # forward 300-sample energy reaches 12/22/38 % of the peak at 1000-300+12, +22, +38
    assert tr.indices == (738, 722, 712) and tr.rule == "middle"
    assert (tr.start, tr.stop) == (722, 1522)
    x2 = np.zeros(1000)
    x2[950:] = 5.0
    tr2 = isolate_transient(x2, 800)
    assert (tr2.start, tr2.stop) == (200, 1000)  # moved back to keep 800 samples


# ---- length ------------------------------------------------------------------------------------------------------
def test_fit_length_trims_and_pads_with_last_value_plus_noise():
    x = np.arange(10.0).reshape(5, 2)
    rng = np.random.default_rng(0)
    assert fit_length(x, 3, 0.0, rng).tolist() == x[:3].tolist()
    padded = fit_length(x, 8, np.array([0.0, 0.0]), rng)
    assert padded[5:].tolist() == [[8.0, 9.0]] * 3
    long = fit_length(x, 20005, np.array([0.5, 0.0]), np.random.default_rng(1))
    assert long[5:, 0].mean() == pytest.approx(8.0, abs=0.02) and long[5:, 0].std() == pytest.approx(0.5, rel=0.03)
    assert np.all(long[5:, 1] == 9.0)
    again = fit_length(x, 20005, np.array([0.5, 0.0]), np.random.default_rng(1))
    assert np.array_equal(long, again)


def test_residual_std_is_the_noise_the_filter_removed():
    raw = np.array([[1.0], [3.0], [1.0], [3.0]])
    assert residual_std(raw, np.full((4, 1), 2.0)).tolist() == [1.0]


# ---- pose --------------------------------------------------------------------------------------------------------
def test_delta_position_base_and_start_tcp_frame():
    pose = np.array([[1.0, 2.0, 3.0, np.pi, 0, 0], [1.0, 2.0, 2.99, np.pi, 0, 0], [1.01, 2.0, 2.99, np.pi, 0, 0]])
    np.testing.assert_allclose(delta_position(pose, "base"), [[0, 0, 0], [0, 0, -0.01], [0.01, 0, -0.01]], atol=1e-12)
    # tool pointing down: moving down in base is +z of the tool, base +x stays tool +x
    np.testing.assert_allclose(delta_position(pose, "tcp"), [[0, 0, 0], [0, 0, 0.01], [0.01, 0, 0.01]], atol=1e-12)
    with pytest.raises(ValueError):
        delta_position(pose, "world")


def test_delta_rotation_about_the_start_tool_axis_across_the_rotvec_flip():
    # tool pointing down (pi about base x), then turned about its own axis by 30 and by 170 degrees: the rotation
    # vectors of the later samples flip sign near pi, the turn since the start must not
    base = Rotation.from_rotvec([np.pi, 0, 0])
    turns = np.deg2rad([0.0, 30.0, 170.0, -40.0])
    rv = np.array([(base * Rotation.from_rotvec([0, 0, a])).as_rotvec() for a in turns])
    pose = np.concatenate([np.zeros((4, 3)), rv], axis=1)
    np.testing.assert_allclose(delta_rotation(pose), np.column_stack([np.zeros((4, 2)), turns]), atol=1e-9)


# ---- scaling -----------------------------------------------------------------------------------------------------
def test_standard_scaler_per_channel_over_recordings_and_time():
    X = np.array([[[1.0, 3.0], [5.0, 5.0]], [[1.0, 3.0], [5.0, 5.0]]])  # (2 recordings, 2 channels, 2 samples)
    s = StandardScaler.fit(X)
    assert s.mean.tolist() == [2.0, 5.0] and s.std.tolist() == [1.0, 1.0]  # constant channel: std 1
    assert s.transform(X[0]).tolist() == [[-1.0, 1.0], [0.0, 0.0]]
    assert StandardScaler.from_dict(s.to_dict()).transform(X[0]).tolist() == [[-1.0, 1.0], [0.0, 0.0]]


# ---- CWT ---------------------------------------------------------------------------------------------------------
def test_scaleogram_shape_range_and_frequency_of_the_peak():
    import pywt

    t = np.arange(1000) / 500.0
    x = np.sin(2 * np.pi * 20 * t)
    s = scaleogram(x)
    assert s.shape == (128, 1000) and s.min() >= 0 and s.max() == pytest.approx(1.0)
    scale = int(np.argmax(s[:, 400:600].mean(axis=1))) + 1
    # the Morlet centre frequency at that scale is the signal's 20 Hz (within a scale step)
    assert pywt.scale2frequency("morl", scale) * 500 == pytest.approx(20, rel=0.06)
    assert scaleogram(x, 16, time_pool=8).shape == (16, 125)
    assert not scaleogram(np.ones(100), 8).any()


def test_band_scaleogram_rows_span_the_band_and_find_a_slow_oscillation():
    import pywt

    scales = band_scales(128, (1.0, 30.0))
    freqs = pywt.central_frequency("morl") * 500.0 / scales
    assert freqs[0] == pytest.approx(30.0) and freqs[-1] == pytest.approx(1.0)
    assert np.all(np.diff(freqs) < 0) and np.allclose(freqs[1:] / freqs[:-1], freqs[1] / freqs[0])  # geometric
    t = np.arange(1500) / 500.0
    s = scaleogram(np.sin(2 * np.pi * 2.5 * t), 128, band_hz=(1.0, 30.0))
    row = int(np.argmax(s[:, 500:1000].mean(axis=1)))
    assert freqs[row] == pytest.approx(2.5, rel=0.06)  # below the 3.2 Hz that scales 1..128 reach
    with pytest.raises(ValueError, match="CWT band"):
        band_scales(16, (30.0, 1.0))


# ---- augmentation ------------------------------------------------------------------------------------------------
def test_translate_fills_with_edge_values():
    x = np.array([[1.0, 2, 3, 4]])
    assert translate(x, 1).tolist() == [[1, 1, 2, 3]]
    assert translate(x, -2).tolist() == [[3, 4, 4, 4]]
    assert translate(x, 0).tolist() == x.tolist()


def test_time_dilate_by_interpolation_keeps_length():
    x = np.array([[0.0, 2, 4, 6, 8]])
    assert time_dilate(x, 2.0).tolist() == [[0, 1, 2, 3, 4]]  # slowed down: sample k shows time k/2
    assert time_dilate(x, 0.5).tolist() == [[0, 4, 8, 8, 8]]  # sped up, held at the end


def test_white_noise_per_channel_std():
    x = np.zeros((2, 50000))
    y = add_white_noise(x, np.array([0.0, 2.0]), np.random.default_rng(0))
    assert np.all(y[0] == 0) and y[1].std() == pytest.approx(2.0, rel=0.02)


# ---- the chain ---------------------------------------------------------------------------------------------------
def _rec(n=1000, fz_base=-4.0, dt=0.002):
    pose = np.zeros((n, 6))
    pose[:, 3] = np.pi
    pose[:, 2] = 0.2 - np.linspace(0, 0.004, n)
    w = np.zeros((n, 6))
    w[:, 2] = fz_base
    return Recording(t=np.arange(n) * dt, tcp_pose=pose, wrench=w, q=np.zeros((n, 6)))


def test_preprocess_chain_channels_units_and_length():
    cfg = PreprocessConfig(channels=("Fz", "dZ", "Fx"), target_length=1200, gains={"dZ": 1000.0})
    p = preprocess(_rec(), cfg)
    assert p.x.shape == (3, 1200) and p.window == (0, 1000)
    # base Fz -4 with the tool pointing down: R^T gives +4 along tool z, negated (the paper) -> -4
    np.testing.assert_allclose(p.x[0], -4.0, atol=1e-9)
    assert p.x[1, 999] == pytest.approx(4.0)  # 4 mm along the tool axis, in mm through the gain
    assert np.all(p.x[1, 1000:] == p.x[1, 999])  # delta pose has no noise: padding holds the last value
    np.testing.assert_allclose(p.x[2], 0.0, atol=1e-12)
    assert np.array_equal(preprocess(_rec(), cfg).x, p.x)  # same recording, same input


def test_preprocess_refuses_unusable_recordings():
    cfg = PreprocessConfig(channels=("Fz",), target_length=100)
    with pytest.raises(UnusableRecording, match="sample rate 250.0 Hz"):
        preprocess(_rec(dt=0.004), cfg)
    bad = _rec()
    bad.wrench[5, 1] = np.nan
    with pytest.raises(UnusableRecording, match="non-finite"):
        preprocess(bad, cfg)
    with pytest.raises(UnusableRecording, match="fewer than"):
        preprocess(_rec(n=20), cfg)
    with pytest.raises(ValueError, match="unknown channels"):
        PreprocessConfig(channels=("Fq",), target_length=10)


def test_preprocess_isolates_the_button_transient():
    rec = _rec(n=1600, fz_base=0.0)
    rec.wrench[900:1000, 2] = -6.0  # a press (reads +6 along the tool z, negated: -6) late in the recording
    cfg = PreprocessConfig(channels=("Fz",), target_length=800, transient_isolation=True)
    p = preprocess(rec, cfg)
    assert p.transient is not None and p.transient.rule == "middle"
    assert p.window[0] < 900 < 1000 < p.window[1] and p.window[1] - p.window[0] == 800
    assert p.x[0].min() < -5.0


# ---- channel analysis --------------------------------------------------------------------------------------------
def test_analysis_ranks_active_channels_and_groups_correlated_ones():
    rng = np.random.default_rng(0)
    n, L = 40, 200
    base = rng.normal(0, 1, (n, 1, L)).cumsum(axis=2)
    X = np.concatenate([base, 2 * base + rng.normal(0, 0.01, (n, 1, L)), rng.normal(0, 1, (n, 1, L)).cumsum(axis=2),
                        rng.normal(0, 1e-4, (n, 1, L))], axis=1)
    a = analysis.analyze(X, ["A", "B", "C", "D"])
    assert a["energy_ranking"][-1][0] == "D" and "D" not in a["proposed_channels"]
    assert ["A", "B"] in a["proposed_branches"] and ["C"] in a["proposed_branches"]
    assert analysis.branch_groups(np.eye(3), ["x", "y", "z"]) == [["x"], ["y"], ["z"]]
