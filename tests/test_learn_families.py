"""The paper's other three families learn, not only the default 1D-CNN: FF_ANN, 2D-CNN on scaleograms and the
hybrid, each trained through ``arto-exec train --arch`` on synthetic buttons and judged by ``arto-exec evaluate`` on
fresh ones; the scaleogram models reload from disk and explain a verdict with a 2D Grad-CAM map."""

from __future__ import annotations

import json

import numpy as np
import pytest

from arto_exec.cli import main
from arto_exec.learn.dataset import scaleogram_stack, tensors
from arto_exec.learn.gradcam import grad_cam
from arto_exec.learn.plugin import validator_for
from test_learn_synth import button, data_set

QUICK = ["--set", "training.epochs=25", "--set", "training.patience=10"]
SLOW = ["--set", "training.epochs=60", "--set", "training.patience=20"]  # FF_ANN: 25 epochs leave it unsure
# scaleograms at a tenth of the shipped cost (32 scales, narrower layers): the toy data need no more
SMALL_2D = ["--set", "scales=32", "--set", "conv2d=[[8,[5,5],[2,2]],[16,[3,3],[2,2]],[16,[3,3],[2,2]]]"]


@pytest.fixture(scope="module")
def folders(tmp_path_factory):
    root = tmp_path_factory.mktemp("families")
    for name, seed, n in (("train", 1, 60), ("test", 2, 20)):
        for i, rec in enumerate(data_set(button, [0, 1] * n, seed=seed)):
            rec.save(root / name / f"rec_{i:03d}.npz")
    return root


@pytest.fixture(scope="module")
def models(folders):
    out = {}
    for arch in ("ff", "2d", "hybrid"):
        model = folders / f"model_{arch}"
        assert main(["train", "--component", "button", "--data", str(folders / "train"), "--out", str(model),
                     "--arch", arch, "--json", *(SLOW if arch == "ff" else QUICK + SMALL_2D)]) == 0
        out[arch] = model
    return out


@pytest.mark.parametrize("arch", ["ff", "2d", "hybrid"])
def test_family_learns_and_never_passes_a_failed_press(arch, models, folders, capsys):
    capsys.readouterr()
    assert main(["evaluate", "--component", "button", "--data", str(folders / "test"), "--model",
                 str(models[arch]), "--json"]) == 0
    ev = json.loads(capsys.readouterr().out)
    assert ev["macro_f1"] >= 0.9, ev
    # out-of-distribution thresholds fitted on 24 validation recordings abstain on about 1 in 10 fresh ones
    assert ev["false_pass_rate"] == 0.0 and ev["inconclusive_rate"] <= 0.2, ev
    meta = json.loads((models[arch] / "metadata.json").read_text())
    kinds = sorted({b["kind"] for b in meta["network"]["branches"]})
    assert kinds == {"ff": ["dense"], "2d": ["2d"], "hybrid": ["1d", "2d"]}[arch]


@pytest.mark.parametrize("arch", ["2d", "hybrid"])
def test_scaleogram_model_reloads_and_explains_in_2d(arch, models, tmp_path):
    v = validator_for("button", models[arch])
    assert v.cfg["cwt_band_hz"] == [1.0, 30.0] and v.model.net.scales == 32
    rec = button(1, np.random.default_rng(5))
    rec.meta["step_id"] = "p1"
    verdict = v.validate(rec, expected_class=1, evidence_dir=tmp_path)
    assert verdict.class_index == 1
    assert (tmp_path / "p1.gradcam.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    prep = v.analyse([rec], [1])[0].prep
    xt, st = tensors(v.model.scaler.transform(prep.x)[None], scaleogram_stack(prep.x[None], v.cfg))
    cams, _ = grad_cam(v.model.net, xt, st, 1)
    maps_2d = [c for c in cams if c.kind == "2d"]
    assert maps_2d and all(c.cam.shape == (32, prep.x.shape[1] // v.model.net.time_pool) for c in maps_2d)
    assert all(c.time_map.shape == (prep.x.shape[1],) for c in cams)
