"""The trained validator end to end on a tiny model (seconds): verdicts, abstention, hash check, plugin, CLI."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

from arto_exec.cli import main
from arto_exec.learn.model_io import WEIGHTS
from arto_exec.learn.plugin import MODELS_ENV, validator_for
from arto_exec.learn.validator import AbstainingValidator, ModelValidator
from arto_exec.recording import Recording
from test_learn_synth import button, data_set, recording


QUICK = ["--set", "training.epochs=25", "--set", "training.patience=10"]  # the toy data need no more


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    """A button model trained through ``arto-exec train`` on 120 synthetic recordings."""
    root = tmp_path_factory.mktemp("button")
    data = root / "data"
    for i, rec in enumerate(data_set(button, [0, 1] * 60, seed=1)):
        rec.save(data / f"rec_{i:03d}.npz")
    model = root / "model"
    assert main(["train", "--component", "button", "--data", str(data), "--out", str(model), "--json",
                 *QUICK]) == 0
    return {"data": data, "model": model}


@pytest.fixture(scope="module")
def validator(trained):
    v = validator_for("button", trained["model"])
    assert isinstance(v, ModelValidator)
    return v


def test_trained_validator_classifies_fresh_recordings(validator):
    rng = np.random.default_rng(99)
    fresh = [button(k, rng) for k in [0, 1] * 10]
    verdicts = [validator.validate(r, expected_class=1) for r in fresh]
    given = [(v.class_index, r.label) for v, r in zip(verdicts, fresh) if v.abstain_reason is None]
    assert len(given) >= 18
    assert all(c == k for c, k in given)
    assert all(v.confidence >= validator.model.thresholds["confidence"] for v in verdicts if v.abstain_reason is None)


def test_verdict_carries_gradcam_evidence_figure(validator, tmp_path):
    rec = button(1, np.random.default_rng(3))
    rec.meta["step_id"] = "s3"
    v = validator.validate(rec, expected_class=1, evidence_dir=tmp_path)
    assert v.evidence["figure"] == "s3.gradcam.png"
    assert (tmp_path / "s3.gradcam.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert v.evidence["gradcam"] == "max"
    assert v.evidence["transient"]["rule"] in ("middle", "38%", "smallest")
    p = v.evidence["plausibility"]
    assert set(p) >= {"event_region", "mass_in_event", "plausible"}
    assert v.model["sha256"] == validator.model.sha256


def test_pure_noise_is_out_of_distribution(validator):
    rng = np.random.default_rng(4)
    rec = recording(rng.normal(0, 5, 900), np.zeros(900), rng, noise=5.0)
    v = validator.validate(rec, expected_class=1)
    assert v.class_index is None and v.abstain_reason.startswith("out of distribution")


def test_recording_of_another_component_type_is_refused(validator):
    rng = np.random.default_rng(5)
    n = 2000
    t = np.arange(n)
    # a toggle: lateral push over centre, hardly any force along the tool axis, no travel along it
    rec = recording(np.full(n, 0.5), np.zeros(n), rng)
    rec.wrench[:, 0] += 8 * np.clip((t - 500) / 300, 0, 1) * (t < 1400)
    v = validator.validate(rec, expected_class=1)
    assert v.class_index is None and v.abstain_reason.startswith("out of distribution")
    rec.meta["component_type"] = "switch"
    v = validator.validate(rec, expected_class=1)
    assert v.class_index is None and "component type 'switch'" in v.abstain_reason


def test_unusable_recording_abstains_with_the_reason(validator):
    rec = button(1, np.random.default_rng(6))
    rec.t = rec.t * 2  # 250 Hz
    v = validator.validate(rec, expected_class=1)
    assert v.class_index is None and "sample rate" in v.abstain_reason


def test_tampered_weights_are_refused(trained, tmp_path):
    d = tmp_path / "tampered"
    shutil.copytree(trained["model"], d)
    data = bytearray((d / WEIGHTS).read_bytes())
    data[-3] ^= 0x01
    (d / WEIGHTS).write_bytes(bytes(data))
    v = validator_for("button", d)
    assert isinstance(v, AbstainingValidator)
    verdict = v.validate(button(1, np.random.default_rng(0)), expected_class=1)
    assert verdict.class_index is None and verdict.abstain_reason.startswith("model file hash mismatch")


def test_no_model_means_abstention_not_a_guess(tmp_path, monkeypatch, plugins):
    monkeypatch.setenv(MODELS_ENV, str(tmp_path))
    v = plugins.validator_for(plugins.component_types["knob"], None)
    verdict = v.validate(button(1, np.random.default_rng(0)), expected_class=1)
    assert verdict.class_index is None and verdict.abstain_reason.startswith("no trained model for knob")
    assert v.info()["sha256"] is None


def test_plugin_finds_the_model_under_the_models_root(trained, tmp_path, monkeypatch, plugins):
    shutil.copytree(trained["model"], tmp_path / "button")
    monkeypatch.setenv(MODELS_ENV, str(tmp_path))
    v = plugins.validator_for(plugins.component_types["button"], None)
    assert isinstance(v, ModelValidator)
    info = v.info()
    assert info["type"] == "button" and len(info["sha256"]) == 64 and "pass_confidence" in info["thresholds"]


def test_training_is_deterministic(trained):
    from arto_exec.learn.cli import parse_overrides
    from arto_exec.learn.train import train
    from arto_exec.plugins import get_plugins

    ct = get_plugins().component_types["button"]
    recs = [Recording.load(p) for p in sorted(trained["data"].glob("*.npz"))]
    model, _ = train("button", recs, plugin_cfg=ct.validator, classes=ct.classes, seed=0,
                     overrides=parse_overrides(QUICK[1::2]))
    meta = json.loads((trained["model"] / "metadata.json").read_text())
    model.save(trained["model"].parent / "again")
    assert model.sha256 == meta["sha256"]


def _write_csv(path, rec: Recording, label=None):
    header = "Timestamp,Pose_X,Pose_Y,Pose_Z,Pose_Rx,Pose_Ry,Pose_Rz,Force_X,Force_Y,Force_Z,Torque_X,Torque_Y,Torque_Z,Y"
    lines = [header]
    for i in range(len(rec)):
        vals = [rec.t[i], *rec.tcp_pose[i], *rec.wrench[i]]
        row = ",".join(repr(float(v)) for v in vals)
        lines.append(row + ("," + (f"{label}.0" if i == 0 and label is not None else "")))
    path.write_bytes(("\r\n".join(lines) + "\r\n").encode())


def test_cli_validate_npz_and_csv_json(trained, tmp_path, capsys):
    rng = np.random.default_rng(11)
    good, bad = button(1, rng), button(0, rng)
    good.save(tmp_path / "good.npz")
    _write_csv(tmp_path / "bad.csv", bad, label=0)
    code = main(["validate", "--component", "button", "--model", str(trained["model"]), str(tmp_path / "good.npz"),
                 str(tmp_path / "bad.csv"), "--json"])
    rows = json.loads(capsys.readouterr().out)
    assert [set(r) >= {"file", "class_index", "class_label", "outcome", "confidence"} for r in rows] == [True, True]
    assert rows[0]["outcome"] == "PASS" and rows[0]["class_index"] == 1
    assert rows[1]["outcome"] in ("FAIL", "INCONCLUSIVE") and rows[1]["label"] == 0
    assert code == 1  # not everything passed


def test_cli_evaluate_json_keys_and_fractions(trained, tmp_path, capsys):
    for i, rec in enumerate(data_set(button, [0, 1] * 15, seed=123)):
        rec.save(tmp_path / f"t{i}.npz")
    assert main(["evaluate", "--component", "button", "--data", str(tmp_path), "--model", str(trained["model"]),
                 "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    for k in ("macro_f1", "per_class_f1", "confusion_matrix", "false_pass_rate", "inconclusive_rate"):
        assert k in out
    assert 0.9 <= out["macro_f1"] <= 1.0 and 0 <= out["false_pass_rate"] <= 1 and out["inconclusive_rate"] <= 0.2
    assert np.sum(out["confusion_matrix"]) == 30


def test_cli_errors_are_one_line_input_errors(tmp_path, capsys):
    assert main(["validate", "--component", "nonesuch", str(tmp_path / "x.npz")]) == 2
    assert "unknown component type 'nonesuch'" in capsys.readouterr().err
    assert main(["evaluate", "--component", "button", "--data", str(tmp_path / "missing")]) == 2
    (tmp_path / "d").mkdir()
    rec = button(1, np.random.default_rng(0))
    rec.meta["component_type"] = "knob"
    rec.save(tmp_path / "d" / "k.npz")
    assert main(["train", "--component", "button", "--data", str(tmp_path / "d"), "--out", str(tmp_path / "m")]) == 2
    assert "meta.component_type: is 'knob', not 'button'" in capsys.readouterr().err


def test_cli_train_analyze_reports_channels(trained, capsys):
    assert main(["train", "--component", "button", "--data", str(trained["data"]), "--analyze", "--json"]) == 0
    a = json.loads(capsys.readouterr().out)["analysis"]
    assert a["energy_ranking"][0][0] in ("Fz", "dZ") and a["proposed_branches"]
    assert a["declared_channels"] == ["Fz", "Tx", "Ty", "dZ"]


def test_batch_and_single_verdicts_agree(validator):
    rng = np.random.default_rng(21)
    recs = [button(0, rng), button(1, rng, n=700)]  # the second one needs padding
    batch = validator.analyse(recs, [1, 1])
    single = validator.validate(recs[1], expected_class=1)
    assert np.array_equal(np.asarray(single.probabilities), batch[1].probabilities)
