"""Push-button in the simulator: the checks of ``test_sim_components_base`` for this type."""

from __future__ import annotations

from test_sim_components_base import ComponentChecks

from arto_exec.plugins import get_plugins

TYPE = "button"


class TestButton(ComponentChecks):
    TYPE = "button"
    LENGTH = (400, 1400)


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
