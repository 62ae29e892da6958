"""The checks every component type's simulation must pass; ``test_components_<type>.py`` runs them for its type.

In the simulator the type's program actuates its mechanism: a nominal action lands in the success class for the
commanded target, each catalog fault in its declared class in at least 90 % of randomised trials (10 per
condition, fixed seeds), every class of the taxonomy is produced, and recordings are about as long as the real ones.
"""

from __future__ import annotations

from functools import lru_cache

from arto_exec.plugins import get_plugins
from arto_exec.robot.sim.datagen import mechanism_faults, trial

TRIALS = 10
SHARE = 0.9


@lru_cache(maxsize=None)
def trials_of(type_name: str) -> dict:
    """(condition, class it should produce) -> the trials, run once per type and test session."""
    ct = get_plugins().component_types[type_name]
    out = {}
    for c in ct.sim_nominal_classes:
        out[("nominal", c)] = [trial(type_name, 1000 * c + i, target_class=c) for i in range(TRIALS)]
    for f in mechanism_faults(ct):
        out[(f, ct.faults[f].expected_class)] = [trial(type_name, 7000 + i, fault=f) for i in range(TRIALS)]
    return out


class ComponentChecks:
    TYPE = ""
    LENGTH = (0, 10**6)  # median recording length [samples], near the real recordings of the type

    @property
    def outcomes(self) -> dict:
        return trials_of(self.TYPE)

    def test_nominal_action_lands_in_the_success_class(self):
        outcomes = self.outcomes
        for (cond, c), runs in outcomes.items():
            if cond == "nominal":
                assert all(r["declared"] == c for r in runs)  # success_class of the commanded target
                labels = [r["label"] for r in runs]
                assert sum(lab == c for lab in labels) >= SHARE * len(runs), (c, labels)

    def test_each_fault_lands_in_its_declared_class(self):
        outcomes = self.outcomes
        missed = {}
        for (cond, c), runs in outcomes.items():
            labels = [r["label"] for r in runs]
            if cond != "nominal" and sum(lab == c for lab in labels) < SHARE * len(runs):
                missed[cond] = labels
        assert not missed, missed

    def test_every_class_of_the_taxonomy_is_produced(self):
        outcomes = self.outcomes
        ct = get_plugins().component_types[self.TYPE]
        assert {r["label"] for runs in outcomes.values() for r in runs} == set(ct.classes)

    def test_recording_length_is_near_the_real_ones(self):
        outcomes = self.outcomes
        lengths = sorted(len(r["recording"]) for runs in outcomes.values() for r in runs
                         if r["recording"].meta["robot_error"] is None)
        assert self.LENGTH[0] <= lengths[len(lengths) // 2] <= self.LENGTH[1], lengths
