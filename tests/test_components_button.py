"""Push-button: in the simulator, the button program actuates its mechanism; a nominal action lands in the success
class, each catalog fault in its declared class in at least 90 % of randomised trials, every class is produced."""

from __future__ import annotations

import pytest

from arto_exec.plugins import get_plugins
from arto_exec.robot.sim.datagen import mechanism_faults, trial

TYPE = "button"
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
    assert 400 <= median <= 1400, lengths


def test_label_follows_the_physics_not_the_fault_name():
    """A stiff spring (sized against the declared command) pressed with a much larger force still gets pressed:
    the recording is labelled pressed although the fault's declared class is 0."""
    import numpy as np

    from arto_exec.actuation import ActuationContext
    from arto_exec.recording import Recorder
    from arto_exec.robot.sim.datagen import scene_for
    from arto_exec.robot.sim.robot import SimRobot
    from arto_exec.robot.supervisor import Limits, Supervisor

    ct = get_plugins().component_types[TYPE]
    sc = {"params": {"travel_m": 0.003, "snap_at_m": 0.0015, "actuation_force_n": 3.0, "command_force_n": 5.0},
          "state": "off", "action": "press", "args": {}, "max_force_n": 50.0}
    scene = scene_for(ct, sc, np.random.default_rng(5))
    robot = SimRobot([scene.component], scene.q, rng=np.random.default_rng(6), tool=scene.tool)
    cid = scene.component.id
    robot.set_fault(cid, "stiff_spring")
    true_force = robot.mechanisms[cid].f_act
    assert true_force >= 2.0 * 5.0
    robot.zero_ft_sensor()
    p0 = np.array(robot.arm.pl)
    ctx = ActuationContext(robot=robot, component=scene.component, ctype=ct, action="press",
                           args={"force_n": 1.8 * true_force}, state="off",
                           approach=ct.approach(scene.component, "press", {}),
                           supervisor=Supervisor(Limits(90.0, 5.0, p0 - 0.5, p0 + 0.5)), recorder=Recorder())
    ctx.last = robot.state()
    ct.actuate(ctx)
    truth = robot.ground_truth(cid, "press", ctx.args, "off")
    assert truth["fault"] == "stiff_spring" and ct.faults["stiff_spring"].expected_class == 0
    assert truth["label"] == 1
