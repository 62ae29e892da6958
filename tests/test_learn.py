"""Grad-CAM, calibration, the false-pass metric and the threshold policy, on models whose answer is known; the
commanded class, the loss weights, --set overrides and the simulator provenance, on hand-made cases."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from arto_exec.errors import InputError
from arto_exec.learn.calibration import fit_temperature, nll, softmax
from arto_exec.learn.cli import parse_overrides
from arto_exec.learn.dataset import commanded_class
from arto_exec.learn.gradcam import grad_cam
from arto_exec.learn.metrics import ABSTAIN, evaluation, false_pass_rate, false_passes, macro_f1, confusion_matrix
from arto_exec.learn.nets import BranchNet, BranchSpec
from arto_exec.learn.ood import Mahalanobis
from arto_exec.learn.policy import UNKNOWN_COMMAND, choose_thresholds, decide, resolve_commanded
from arto_exec.learn.provenance import changed_files, simulator_sources
from arto_exec.learn.train import at_risk_weights, train
from arto_exec.recording import Recording


def _one_channel_net(global_pool: str = "max") -> BranchNet:
    """Two 1D branches; only branch 0 (channel 0) has weights: a moving average whose maximum drives class 1."""
    specs = [BranchSpec("1d", (0,), ((2, 20, 5),), global_pool=global_pool),
             BranchSpec("1d", (1,), ((2, 20, 5),), global_pool=global_pool)]
    net = BranchNet(specs, 1000, 2, dense=(), dropout=0.0)
    with torch.no_grad():
        for p in net.parameters():
            p.zero_()
        net.branches[0].body[0].weight[0].fill_(1 / 20)
        net.out.weight[1, 0] = 1.0
        net.out.weight[0, 0] = -1.0
    return net.eval()


@pytest.mark.parametrize("pooling,global_pool", [("max", "max"), ("mean", "max"), ("max", "maxmean")])
def test_gradcam_lights_up_the_only_channel_and_span_the_network_reads(pooling, global_pool):
    x = np.abs(np.random.default_rng(0).normal(0, 0.05, (1, 2, 1000))).astype(np.float32)
    x[0, 0, 300:400] += 3.0
    x[0, 1, 700:800] += 3.0  # a bump in the channel nobody reads
    net = _one_channel_net(global_pool)
    assert net.out.in_features == (4 if global_pool == "max" else 8)  # maxmean: max and mean of every filter
    cams, logits = grad_cam(net, torch.as_tensor(x), None, 1, pooling)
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


# ---- what a recording was commanded to reach, and the loss weights that follow ---------------------------------
def _sim_meta(action: str, args: dict, state, params: dict, label: int) -> Recording:
    n = 60
    return Recording(np.arange(n) / 500.0, np.zeros((n, 6)), np.zeros((n, 6)), np.zeros((n, 6)),
                     meta={"action": action, "args": args, "state_before": state, "label": label,
                           "params": {"component": params}})


def test_commanded_class_follows_the_recorded_action(plugins):
    knob, switch = plugins.component_types["knob"], plugins.component_types["switch"]
    turned_back_two = _sim_meta("rotate", {"detents": -2}, 5, {"detents": 8, "detent_torque_nm": 0.3}, 5)
    assert commanded_class(turned_back_two, [1, 2, 3], knob) == 2
    a_to_c = _sim_meta("toggle", {"to": "C"}, "A", {"positions": ["A", "B", "C"], "throw_force_n": 5.0}, 1)
    assert commanded_class(a_to_c, [1, 2], switch) == 2
    assert commanded_class(a_to_c, [1, 2]) == UNKNOWN_COMMAND  # without the plugin: the pessimistic rule
    no_params = _sim_meta("toggle", {"to": "C"}, "A", {}, 1)  # a switch cannot tell without its positions
    assert commanded_class(no_params, [1, 2], switch) == UNKNOWN_COMMAND
    a_to_c.meta["expected_class"] = 1  # an explicit command wins
    assert commanded_class(a_to_c, [1, 2], switch) == 1


def test_at_risk_recordings_weigh_false_pass_weight():
    labels = np.array([0, 1, 2, 1, 0])
    commanded = np.array([1, 1, 1, 2, UNKNOWN_COMMAND])
    w, n = at_risk_weights(labels, commanded, {"training": {"false_pass_weight": 3.0}, "success_classes": [1, 2]})
    # a pass would be wrong for: 0 (failure), 2 (another success than commanded), 3 (likewise), 4 (unknown, failure)
    assert w.tolist() == [3.0, 1.0, 3.0, 3.0, 3.0] and n == 4


def test_set_overrides_nest_by_dots_and_refuse_bad_json():
    assert parse_overrides(["training.epochs=60", "conv=[[8,20,5]]", "training.lr_schedule=\"cosine\""]) == {
        "training": {"epochs": 60, "lr_schedule": "cosine"}, "conv": [[8, 20, 5]]}
    with pytest.raises(InputError):
        parse_overrides(["training.epochs=sixty"])


def test_simulator_provenance_names_the_changed_file(tmp_path):
    for rel in ("arto_exec/robot/sim/a.py", "plugins/components/b.py", "plugins/components/notes.txt"):
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / rel).write_text("x = 1\n")
    before = simulator_sources(tmp_path)
    assert sorted(before["files"]) == ["arto_exec/robot/sim/a.py", "plugins/components/b.py"]
    (tmp_path / "plugins/components/b.py").write_text("x = 2\n")
    after = simulator_sources(tmp_path)
    assert after["sha256"] != before["sha256"] and changed_files(before, after) == ["plugins/components/b.py"]


def test_training_skips_unusable_recordings_and_counts_them():
    from test_learn_synth import button, data_set

    recs = data_set(button, [0, 1] * 15, seed=4)
    short = button(1, np.random.default_rng(5))
    recs.append(Recording(short.t[:30], short.tcp_pose[:30], short.wrench[:30], short.q[:30], dict(short.meta)))
    model, _ = train("button", recs, plugin_cfg=None, classes={0: "fail", 1: "pressed"}, seed=0,
                     overrides={"training": {"epochs": 2, "patience": 2}})
    assert model.extra["training"]["unusable_skipped"] == 1
    assert sum(model.extra["training"]["split"].values()) == 30


def test_program_evidence_turns_claimed_passes_of_flagged_recordings_into_abstentions():
    from arto_exec.learn.cli import with_program_evidence

    def rec(failure):
        r = _sim_meta("toggle", {}, "A", {}, 0)
        r.meta["notes"] = {"failure": failure} if failure else {}
        return r

    recs = [rec("push stopped short"), rec(None), rec("push stopped short"), rec("push stopped short")]
    y = np.array([0, 0, 0, 1])  # the last one succeeded although the program flagged it
    pred = np.array([1, 1, 0, 1])  # a false pass the program catches, one it cannot, a correct FAIL, a pass
    out = with_program_evidence(recs, y, pred, np.array([1, 1, 1, 1]))
    assert out["flagged"] == 3 and out["flagged_successes"] == 1
    assert out["false_pass_count"] == 1  # only the unflagged one is left
    assert out["inconclusive_rate"] == 0.5
