"""Long sequences of lever moves on the simulated cockpit: every move's physical outcome (the mechanism's ground
truth, not a validator) is the commanded position, so errors do not accumulate from gate to gate.

A lever left a little off its gate by one move must not become a lever the next approach cannot grasp: this once
happened to the FLAP on its way back (it drifted 0.25-0.5 mm per move to the edge of its slot, then sank into the
panel), and the validator passed the moves the mechanism had failed.
"""

from __future__ import annotations

import textwrap

import pytest
from repo_paths import COCKPIT

from arto_exec.planning.planner import Planner
from arto_exec.plugins import Plugins, hookimpl
from arto_exec.procedure.load import load_procedure
from arto_exec.robot.sim.robot import make_sim
from arto_exec.runinfo import Outcome, Verdict
from arto_exec.sequencer import Sequencer


class GroundTruthValidator:
    """Answers what the simulated mechanism did: a PASS here means the lever really is where it was sent."""

    def validate(self, recording, *, component, expected_class, evidence_dir):
        return Verdict(int(recording.meta["ground_truth"]["label"]), "", 1.0)

    def info(self):
        return {"type": "ground truth", "version": "1", "sha256": "0" * 64}


class AlwaysPass(GroundTruthValidator):
    """The worst validator: it passes whatever it is shown."""

    def validate(self, recording, *, component, expected_class, evidence_dir):
        return Verdict(int(expected_class), "", 1.0)


class Oracle:
    def __init__(self, validator=None):
        self.validator = validator or GroundTruthValidator()

    @hookimpl
    def arto_validator(self, component_type, model_dir):
        return self.validator


SEQUENCES = {
    "FLAP": ["1", "2", "3", "FULL", "3", "2", "1", "0", "1", "2", "1", "0"],
    "SPEED_BRAKE": ["1/2", "FULL", "1/2", "RET", "FULL", "RET"],
    "LDG_LEVER": ["UP", "DOWN", "UP", "DOWN"],
}


@pytest.mark.parametrize("component,seed", [("FLAP", 3), ("FLAP", 11), ("SPEED_BRAKE", 5), ("LDG_LEVER", 7)])
def test_every_move_of_a_long_lever_sequence_reaches_its_gate(component, seed, tmp_path):
    steps = "\n".join(f"- {{id: m{i}, action: set, component: {component}, args: {{position: \"{p}\"}}}}"
                      for i, p in enumerate(SEQUENCES[component]))
    text = (f"schema_version: 1\nid: lever_sequence\ntitle: lever sequence\ncockpit: {COCKPIT}\nsteps:\n"
            + textwrap.indent(steps, "  ") + "\n")
    (tmp_path / "p.yaml").write_text(text)
    plugins = Plugins()
    plugins.register(Oracle(), "ground_truth_validator")
    proc = load_procedure(tmp_path / "p.yaml", plugins.component_types)
    robot = make_sim(cockpit=proc.cockpit, seed=seed)
    seq = Sequencer(procedure=proc, robot=robot, plugins=plugins, work_dir=tmp_path / "run", seed=seed,
                    planner=Planner(proc.cockpit, speed_factor=proc.speed_factor))
    out = seq.run()
    bad = [(r.step_id, r.outcome.name, r.class_index, r.cause) for r in out.results if r.outcome is not Outcome.PASS]
    assert not bad, bad
    mech = robot.mechanisms[component]
    assert mech.state() == SEQUENCES[component][-1]
    assert abs(mech.s - mech.gates[mech.index_now()]) < 0.5e-3  # seated near the middle of its slot


@pytest.mark.parametrize("component,position", [("FLAP", "1"), ("FCU_ALT", None)])
def test_a_grasp_on_nothing_is_inconclusive_and_moves_nothing(component, position, tmp_path):
    """The control is 4 cm away from where the cockpit file has it: the Hand-E closes on air, the program stops
    before pulling or turning, and the step is INCONCLUSIVE even though the validator would pass it."""
    import dataclasses

    from arto_exec.robot.sim.robot import SimRobot

    plugins = Plugins()
    plugins.register(Oracle(AlwaysPass()), "always_pass_validator")
    args = f"{{position: \"{position}\"}}" if position else "{detents: 1}"
    action = "set" if position else "rotate"
    text = (f"schema_version: 1\nid: miss\ntitle: miss\ncockpit: {COCKPIT}\nsteps:\n"
            f"  - {{id: s1, action: {action}, component: {component}, args: {args}}}\n")
    (tmp_path / "p.yaml").write_text(text)
    proc = load_procedure(tmp_path / "p.yaml", plugins.component_types)
    comps = [dataclasses.replace(c, position=c.position + 0.04 * c.rotation[:, 1]) if c.id == component else c
             for c in proc.cockpit.components.values()]
    robot = SimRobot(comps, proc.cockpit.home_q, seed=1, tcp_offset_m=float(proc.cockpit.tcp_offset_m))
    state_before = robot.mechanisms[component].state()
    seq = Sequencer(procedure=proc, robot=robot, plugins=plugins, work_dir=tmp_path / "run", seed=1,
                    planner=Planner(proc.cockpit, speed_factor=proc.speed_factor))
    res = seq.run().results[0]
    assert res.outcome is Outcome.INCONCLUSIVE
    assert "gripper closed without detecting" in res.cause
    assert robot.mechanisms[component].state() == state_before



def test_a_lever_that_left_its_gate_a_hair_below_the_plate_is_labelled_by_where_it_went():
    """Ground truth once called a speed brake "not unlocked" (class 0) after it slid from RET to FULL over the chamfer
    7 µm below the plate's top (seen in a simulated overshoot): the label now says it skipped the middle state."""
    import numpy as np

    from arto_exec.plugins import get_plugins
    from arto_exec.robot.sim import datagen
    from arto_components._lever import PLATE

    ct = get_plugins().component_types["speedbrake"]
    scene = datagen.make_scene(ct, np.random.default_rng(4), fault=None, intent_class=3)
    comp = scene.component
    comp.state = "RET"
    mech = ct.mechanism(comp, np.random.default_rng(5), None)
    mech.reset_trackers()
    lift, full = mech.lift, mech.gates[2]
    for s, h in [(0.0, 0.5 * lift), (0.0, 0.849 * lift), (0.5 * full, 0.849 * lift), (full, 0.849 * lift),
                 (full, 0.0)]:
        h_before = mech.h
        mech.s, mech.h = s, h
        mech._track(h_before, 0.002)
    assert mech.max_h < PLATE * lift and mech.state() == "FULL"
    assert mech.label("set", {"position": "1/2"}, "RET") == 2  # moved too far: skipped the middle state
    mech.reset_trackers()  # a lever that stays in its slot below the plate is still "not unlocked"
    mech.h = 0.8 * lift
    mech._track(0.0, 0.002)
    assert mech.label("set", {"position": "RET"}, "FULL") == 0
    mech.reset_trackers()  # ... and so is one that slid onto its own chamfer and fell back into the slot
    for s, h in [(full - 0.004, 0.84 * lift), (full, 0.0)]:
        h_before = mech.h
        mech.s, mech.h = s, h
        mech._track(h_before, 0.002)
    assert mech.state() == "FULL" and mech.label("set", {"position": "RET"}, "FULL") == 0
