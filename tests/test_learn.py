"""Grad-CAM, calibration, the false-pass metric and the threshold policy, on models whose answer is known."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from arto_exec.learn.calibration import fit_temperature, nll, softmax
from arto_exec.learn.gradcam import grad_cam
from arto_exec.learn.metrics import ABSTAIN, evaluation, false_pass_rate, false_passes, macro_f1, confusion_matrix
from arto_exec.learn.nets import BranchNet, BranchSpec
from arto_exec.learn.ood import Mahalanobis
from arto_exec.learn.policy import UNKNOWN_COMMAND, choose_thresholds, decide, resolve_commanded


def _one_channel_net() -> BranchNet:
    """Two 1D branches; only branch 0 (channel 0) has weights: a moving average whose maximum drives class 1."""
    specs = [BranchSpec("1d", (0,), ((2, 20, 5),)), BranchSpec("1d", (1,), ((2, 20, 5),))]
    net = BranchNet(specs, 1000, 2, dense=(), dropout=0.0)
    with torch.no_grad():
        for p in net.parameters():
            p.zero_()
        net.branches[0].body[0].weight[0].fill_(1 / 20)
        net.out.weight[1, 0] = 1.0
        net.out.weight[0, 0] = -1.0
    return net.eval()


@pytest.mark.parametrize("pooling", ["max", "mean"])
def test_gradcam_lights_up_the_only_channel_and_span_the_network_reads(pooling):
    x = np.abs(np.random.default_rng(0).normal(0, 0.05, (1, 2, 1000))).astype(np.float32)
    x[0, 0, 300:400] += 3.0
    x[0, 1, 700:800] += 3.0  # a bump in the channel nobody reads
    cams, logits = grad_cam(_one_channel_net(), torch.as_tensor(x), None, 1, pooling)
    assert int(logits.argmax()) == 1
    m0, m1 = cams[0].cam, cams[1].cam
    assert m0.shape == (1000,) and m0.max() == pytest.approx(1.0)
    assert 300 <= int(np.argmax(m0)) < 400
    assert m0[280:420].sum() / m0.sum() > 0.9
    assert not m1.any()  # the unread channel's branch says nothing


def test_gradcam_2d_branch_peaks_on_the_blob():
    specs = [BranchSpec("2d", (0,), ((1, (3, 3), (1, 1)),))]
    net = BranchNet(specs, 100, 2, dense=(), dropout=0.0, scales=16, time_pool=1)
    with torch.no_grad():
        for p in net.parameters():
            p.zero_()
        net.branches[0].body[0].weight.fill_(1 / 9)
        net.out.weight[1, 0] = 1.0
    s = np.zeros((1, 1, 16, 100), dtype=np.float32)
    s[0, 0, 4:8, 60:70] = 1.0
    cams, _ = grad_cam(net.eval(), torch.zeros((1, 1, 100)), torch.as_tensor(s), 1)
    cam = cams[0].cam
    assert cam.shape == (16, 100)
    r, c = np.unravel_index(np.argmax(cam), cam.shape)
    assert 3 <= r <= 8 and 58 <= c <= 71
    assert 58 <= int(np.argmax(cams[0].time_map)) <= 71


def test_gradcam_rejects_unknown_pooling():
    with pytest.raises(ValueError, match="pooling"):
        grad_cam(_one_channel_net(), torch.zeros((1, 2, 1000)), None, 1, "median")


def test_temperature_scaling_lowers_nll_of_an_overconfident_model():
    rng = np.random.default_rng(0)
    z = rng.normal(0, 1.0, (4000, 3))
    p = softmax(z)
    labels = np.array([rng.choice(3, p=row) for row in p])  # z is calibrated by construction
    logits = 4.0 * z  # overconfident by a factor 4
    T = fit_temperature(logits, labels)
    assert T == pytest.approx(4.0, rel=0.1)
    assert nll(logits, labels, T) < nll(logits, labels) - 0.3


def test_false_pass_metric_hand_computed():
    y_true = [0, 0, 1, 1, 2]
    y_pred = [1, ABSTAIN, 1, 0, 1]
    commanded = [1, 1, 1, 1, 1]
    # a pass would be wrong for recordings 0, 1 and 4 (true class != commanded); 0 and 4 were passed
    assert false_passes(y_true, y_pred, commanded) == (2, 3)
    assert false_pass_rate(y_true, y_pred, commanded) == pytest.approx(2 / 3)
    # a different success than commanded is a failure too
    assert false_passes([2], [1], [1]) == (1, 1) and false_passes([1], [2], [1]) == (0, 0)


def test_evaluation_figures_and_macro_f1():
    y = [0, 0, 1, 1]
    raw = [0, 1, 1, 1]
    pred = [0, ABSTAIN, 1, 1]
    e = evaluation(y, pred, raw, [1, 1, 1, 1], 2)
    # raw: class 0 tp 1 fn 1 -> F1 2/3; class 1 tp 2 fp 1 -> F1 4/5
    assert e["per_class_f1"] == pytest.approx([2 / 3, 4 / 5]) and e["macro_f1"] == pytest.approx((2 / 3 + 0.8) / 2)
    assert e["false_pass_rate"] == 0.0 and e["false_pass_rate_without_abstention"] == 0.5
    assert e["inconclusive_rate"] == 0.25 and e["confusion_matrix"] == [[1, 1], [0, 2]]
    assert macro_f1(confusion_matrix([0, 1], [0, 1], 3)) == 1.0  # an absent class does not count


def test_unknown_command_is_resolved_pessimistically():
    y_true = np.array([2, 0, 0])
    y_pred = np.array([2, 3, 0])
    out = resolve_commanded(np.array([UNKNOWN_COMMAND] * 3), y_true, y_pred, [1, 2, 3])
    assert out.tolist() == [2, 3, 1]  # a failure claimed as success 3 counts as commanded 3: a false pass


def test_pass_threshold_sits_above_every_validation_false_pass():
    # validation: class 1 commanded; two failures the model calls success with 0.95 and 0.97
    probs = np.array([[0.05, 0.95], [0.03, 0.97], [0.99, 0.01]] + [[0.001, 0.999]] * 200)
    labels = np.array([0, 0, 0] + [1] * 200)
    cmd = np.ones(len(labels), dtype=int)
    zeros = np.zeros(len(labels))
    policy = {"false_pass_target": 0.005, "pass_floor": 0.9, "confidence_floor": 0.6, "ood_quantile": 1.0,
              "max_inconclusive": 0.03}
    th = choose_thresholds(probs, labels, cmd, zeros, zeros, policy, [1])
    assert 0.97 < th["pass_confidence"] < 0.999
    assert th["validation_false_pass_rate"] == 0.0
    pred, reasons = decide(probs, zeros, zeros, cmd, th)
    assert pred[:3].tolist() == [ABSTAIN, ABSTAIN, 0] and "pass threshold" in reasons[0]
    # a FAIL verdict needs only the general confidence
    assert decide(np.array([[0.7, 0.3]]), np.zeros(1), np.zeros(1), np.ones(1, int), th)[0].tolist() == [0]


def test_mahalanobis_distance_to_nearest_class_mean():
    Z = np.array([[0.0, 0], [2, 0], [0, 2], [2, 2]] * 10, dtype=float)
    m = Mahalanobis.fit(Z, np.array([0, 0, 1, 1] * 10))
    d = m.distance(np.array([[1.0, 0.0], [1.0, 30.0]]))
    assert d[0] < 1e-9 and d[1] > 10
