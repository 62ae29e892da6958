"""The shipped models (models/<type>/): each loads, matches its recorded sha256, says where its data came from,
and passes freshly simulated nominal actions of its type that the simulated mechanism says succeeded."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from arto_exec.learn.dataset import commanded_class
from arto_exec.learn.model_io import METADATA, WEIGHTS
from arto_exec.learn.plugin import validator_for
from arto_exec.learn.validator import ModelValidator
from arto_exec.recording import sha256_file
from arto_exec.robot.sim.datagen import simulate_one

MODELS = Path(__file__).resolve().parents[1] / "models"
TYPES = ("button", "switch", "knob", "flap", "ldg", "speedbrake")
FRESH_SEED = 777  # never a training or evaluation seed (those are 1000+i and 2000+i)


@pytest.mark.parametrize("name", TYPES)
def test_shipped_model_loads_and_matches_its_hash(name):
    d = MODELS / name
    meta = json.loads((d / METADATA).read_text())
    assert meta["sha256"] == sha256_file(d / WEIGHTS)
    v = validator_for(name)  # the plugin's default: models/<type>
    assert isinstance(v, ModelValidator), getattr(v, "reason", "")
    assert v.model.sha256 == meta["sha256"] and v.model.type_name == name
    for key in ("classes", "channels", "preprocessing", "temperature", "thresholds", "training", "training_data",
                "metrics", "evaluation"):
        assert key in meta, key
    train_prov, test_prov = meta["training_data"]["provenance"], meta["evaluation"]["data_provenance"]
    assert train_prov["seed"] == meta["training_data"]["simulation_seeds"][0]
    assert test_prov["seed"] != train_prov["seed"]  # the evaluation data were never seen in training
    assert len(train_prov["simulator_sources"]["sha256"]) == 64
    assert test_prov["simulator_sources"]["sha256"] == train_prov["simulator_sources"]["sha256"]


def test_shipped_models_are_well_under_20_mb():
    total = sum(f.stat().st_size for f in MODELS.rglob("*") if f.is_file())
    assert total < 20e6 / 2


@pytest.mark.parametrize("name", TYPES)
def test_shipped_model_passes_fresh_nominal_recordings(name, plugins):
    ct = plugins.component_types[name]
    v = validator_for(name)
    assert isinstance(v, ModelValidator)
    n = len(ct.classes)
    # balanced simulation aims recording i at class i mod n: the success classes come from nominal actions
    indices = [k + n * j for j in range(2) for k in sorted(ct.sim_nominal_classes)][:3]
    checked = abstained = 0
    for i in indices:
        rec = simulate_one(name, FRESH_SEED, i, 3 * n, balanced=True)
        expected = commanded_class(rec, v.success, ct)
        assert expected == rec.meta["intent_class"]
        if rec.label != expected or rec.meta.get("robot_error"):
            continue  # the mechanism itself failed this nominal action: nothing to pass
        verdict = v.validate(rec, expected_class=expected)
        if verdict.abstain_reason is not None:  # allowed within the INCONCLUSIVE budget, never a wrong class
            abstained += 1
            continue
        assert verdict.class_index == expected, (i, verdict.class_index, verdict.probabilities)
        checked += 1
    assert checked >= 1 and abstained <= 1, (checked, abstained)
