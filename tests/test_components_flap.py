"""FLAP lever: in the simulator, the flap program actuates its mechanism; a nominal action lands in the success
class, each catalog fault in its declared class in at least 90 % of randomised trials, every class is produced."""

from __future__ import annotations

import pytest

from arto_exec.plugins import get_plugins
from arto_exec.robot.sim.datagen import mechanism_faults, trial

TYPE = "flap"
TRIALS = 10


@pytest.fixture(scope="module")
def outcomes():
    ct = get_plugins().component_types[TYPE]
    out = {}
    for c in ct.sim_nominal_classes:
        out[("nominal", c)] = [trial(TYPE, 1000 * c + i, target_class=c) for i in range(TRIALS)]
    for f in mechanism_faults(ct):
        out[(f, ct.faults[f].expected_class)] = [trial(TYPE, 7000 + i, fault=f) for i in range(TRIALS)]
    return out


def test_nominal_action_lands_in_the_success_class(outcomes):
    for (cond, c), runs in outcomes.items():
        if cond != "nominal":
            continue
        labels = [r["label"] for r in runs]
        assert all(r["declared"] == c for r in runs)
        assert sum(lab == c for lab in labels) >= 0.9 * len(runs), (c, labels)


@pytest.mark.parametrize("fault", mechanism_faults(get_plugins().component_types[TYPE]))
def test_fault_lands_in_its_declared_class(outcomes, fault):
    ct = get_plugins().component_types[TYPE]
    declared = ct.faults[fault].expected_class
    labels = [r["label"] for r in outcomes[(fault, declared)]]
    assert sum(lab == declared for lab in labels) >= 0.9 * len(labels), labels


def test_every_class_of_the_taxonomy_is_produced(outcomes):
    ct = get_plugins().component_types[TYPE]
    seen = {r["label"] for runs in outcomes.values() for r in runs}
    assert seen == set(ct.classes), sorted(seen)


def test_recording_length_is_near_the_real_ones(outcomes):
    lengths = sorted(len(r["recording"]) for runs in outcomes.values() for r in runs if r["recording"].meta["robot_error"] is None)
    median = lengths[len(lengths) // 2]
    assert 900 <= median <= 2200, lengths
