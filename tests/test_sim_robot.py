"""The simulated UR5e (``--robot sim``): the Robot protocol as ur_rtde behaves, force mode, F/T sensor, gripper,
robot-level faults that the supervisor (not the simulator) turns into errors, determinism."""

from __future__ import annotations

import numpy as np
import pytest
from repo_paths import COCKPIT

from arto_exec.actuation import ActuationContext
from arto_exec.errors import RobotFault
from arto_exec.plugins import get_plugins
from arto_exec.procedure.load import load_cockpit
from arto_exec.recording import Recorder
from arto_exec.robot.protocol import SAFETY_PROTECTIVE_STOP, Gripper, Robot
from arto_exec.robot.sim import SimRobot, make_sim
from arto_exec.robot.sim.datagen import make_scene, scene_for, simulate_one
from arto_exec.robot.sim.forcemode import FREE_SPEED_PER_N
from arto_exec.robot.sim.sensor import NOISE_STD
from arto_exec.robot.supervisor import Limits, Supervisor


@pytest.fixture(scope="module")
def cockpit():
    return load_cockpit(COCKPIT, get_plugins().component_types)


def free_robot(seed=1):
    q = np.deg2rad([-90.0, -100.0, 110.0, -100.0, -90.0, 0.0])
    return SimRobot([], q, seed=seed)


def cycle(robot):
    robot.wait_period(robot.init_period())
    return robot.state()


def tool_frame(robot):
    """A task frame at the TCP with z along the tool axis (as a component normal facing the tool would be)."""
    from arto_exec.transforms import pose_from_frame

    p, R = robot.arm.p, robot.arm.R
    return list(pose_from_frame(p, np.column_stack([R[:, 0], -R[:, 1], -R[:, 2]]))), R


def test_implements_the_robot_protocol_with_a_hand_e(cockpit):
    robot = make_sim("sim", cockpit=cockpit, seed=3)
    assert isinstance(robot, Robot) and isinstance(robot.gripper, Gripper)
    assert robot.backend == "sim" and robot.ready()
    s = robot.state()
    np.testing.assert_allclose(s.q, cockpit.home_q)
    assert s.tcp_pose.shape == (6,) and s.tcp_force.shape == (6,)
    types = get_plugins().component_types
    for cid, comp in cockpit.components.items():
        mech = robot.mechanisms[cid]
        assert type(mech) is type(types[comp.type].mechanism(comp, np.random.default_rng(0), None))
        assert str(mech.state()) == str(comp.state)


def test_free_space_force_mode_moves_at_the_calibrated_speed_and_holds_the_other_axes():
    robot = free_robot()
    tf, R = tool_frame(robot)
    p0 = robot.arm.p
    force = 6.0
    for _ in range(400):  # 0.8 s: past the start latency and the acceleration
        robot.force_mode(tf, [0, 0, 1, 0, 0, 0], [0, 0, -force, 0, 0, 0], 2, [0.005, 0.005, 0.5, 0.1, 0.1, 0.1])
        cycle(robot)
    pa = robot.arm.p
    for _ in range(100):
        robot.force_mode(tf, [0, 0, 1, 0, 0, 0], [0, 0, -force, 0, 0, 0], 2, [0.005, 0.005, 0.5, 0.1, 0.1, 0.1])
        cycle(robot)
    d = robot.arm.p - pa
    speed = np.linalg.norm(d) / (100 * robot.clock.median_s)
    # -z of the task frame is along the tool axis: the TCP moves forward along its own z
    assert d @ R[:, 2] > 0
    assert speed == pytest.approx(FREE_SPEED_PER_N * force, rel=0.15)
    lateral = (robot.arm.p - p0) - ((robot.arm.p - p0) @ R[:, 2]) * R[:, 2]
    assert np.linalg.norm(lateral) < 1e-4


def test_speed_limit_on_a_compliant_axis_is_respected():
    robot = free_robot()
    tf, _ = tool_frame(robot)
    for _ in range(300):
        robot.force_mode(tf, [0, 0, 1, 0, 0, 0], [0, 0, -20.0, 0, 0, 0], 2, [0.005, 0.005, 0.004, 0.1, 0.1, 0.1])
        cycle(robot)
    pa = robot.arm.p
    for _ in range(100):
        robot.force_mode(tf, [0, 0, 1, 0, 0, 0], [0, 0, -20.0, 0, 0, 0], 2, [0.005, 0.005, 0.004, 0.1, 0.1, 0.1])
        cycle(robot)
    assert np.linalg.norm(robot.arm.p - pa) / (100 * robot.clock.median_s) <= 0.004 * 1.02


def test_servo_j_tracks_a_stream_with_lag_and_settles():
    robot = free_robot()
    q0 = robot.state().q.copy()
    target = q0 + np.deg2rad([10.0, -5.0, 5.0, 0.0, 8.0, 20.0])
    n = 500
    errs = []
    for k in range(n + 150):
        a = min(k / n, 1.0)
        q = q0 + (target - q0) * (3 * a * a - 2 * a * a * a)
        robot.servo_j(q, 0.1, 300.0)
        s = cycle(robot)
        errs.append(np.max(np.abs(s.q - q)))
    assert max(errs[: n]) > 1e-4  # it lags behind a moving target
    assert errs[-1] < 1e-4  # and comes to rest on the last one


def test_zero_ft_sensor_removes_the_bias_and_the_noise_matches_the_fit():
    robot = free_robot(seed=7)
    raw = np.array([cycle(robot).tcp_force for _ in range(200)])
    assert np.max(np.abs(raw[:, :3].mean(axis=0))) > 0.3  # an unzeroed sensor is off by its bias
    robot.zero_ft_sensor()
    w = np.array([cycle(robot).tcp_force for _ in range(3000)])
    assert np.all(np.abs(w[:, :3].mean(axis=0)) < 0.35)
    ratio = w.std(axis=0) / np.asarray(NOISE_STD)
    assert np.all((ratio > 0.6) & (ratio < 1.5)), ratio


def test_sample_timestamps_have_the_real_interval_and_jitter():
    robot = free_robot()
    t = np.array([cycle(robot).t for _ in range(3000)])
    dt = np.diff(t) * 1e3
    assert 2.015 <= np.median(dt) <= 2.045
    assert 0.008 <= dt.std() <= 0.035
    assert np.all(dt > 1.95)


def press_scene(offset_u=0.0, seed=4, randomize=True):
    ct = get_plugins().component_types["button"]
    sc = {"params": {"travel_m": 0.003, "snap_at_m": 0.0015, "actuation_force_n": 4.0, "command_force_n": 8.0,
                     "cap_size_m": 0.014},
          "state": "off", "action": "press", "args": {"hold_s": 0.4}, "max_force_n": 40.0}
    scene = scene_for(ct, sc, np.random.default_rng(seed))
    scene.component.position = scene.component.position + scene.component.x_axis * offset_u
    robot = SimRobot([scene.component], scene.q, rng=np.random.default_rng(seed + 1), tool=scene.tool,
                     randomize=randomize)
    robot.zero_ft_sensor()
    p0 = np.array(robot.arm.pl)
    ctx = ActuationContext(robot=robot, component=scene.component, ctype=ct, action="press", args=sc["args"],
                           state="off", approach=ct.approach(scene.component, "press", {}),
                           supervisor=Supervisor(Limits(40.0, 5.0, p0 - 0.5, p0 + 0.5)), recorder=Recorder())
    ctx.last = robot.state()
    ct.actuate(ctx)
    rec = ctx.recorder.to_recording({})
    return robot, scene, rec


def test_contact_wrench_is_the_reaction_in_base_frame_and_off_axis_presses_give_torque():
    _, scene, centred = press_scene(0.0)
    n = scene.component.normal
    fn = centred.wrench[:, :3] @ n
    assert fn.max() > 4.0  # pressing into the panel: the reported force points out of it (UR convention)
    assert fn.min() > -1.5
    # the finger half on the cap edge: the contact force acts off the tool axis, a torque about the TCP results
    # (sensor crosstalk off, so the torque is the contact's own)
    _, _, centred = press_scene(0.0, randomize=False)
    _, _, edge = press_scene(0.007, randomize=False)

    def arm(rec):  # lever arm of the mean contact wrench (the mean removes the noise, the baseline its zero offset)
        f = rec.wrench[:, :3] @ n
        m = f > 0.5 * f.max()
        base = rec.wrench[:100, 3:].mean(axis=0)
        return np.linalg.norm(rec.wrench[m, 3:].mean(axis=0) - base) / f[m].mean()

    a_c, a_e = arm(centred), arm(edge)
    assert a_c < 0.0012 and a_e > 0.002 and a_e > 2 * a_c, (a_c, a_e)  # metres


def test_mechanism_state_persists_between_actions():
    """A knob turned by one detent stays there; the next action starts from it."""
    ct = get_plugins().component_types["knob"]
    sc = {"params": {"detents": 12, "detent_angle_deg": 30.0, "detent_torque_nm": 0.3, "friction_nm": 0.02,
                     "end_stops": False, "command_torque_nm": 0.6, "diameter_m": 0.025},
          "state": 3, "action": "rotate", "args": {"detents": 1}, "max_force_n": 30.0, "max_torque_nm": 2.0}
    scene = scene_for(ct, sc, np.random.default_rng(21))
    robot = SimRobot([scene.component], scene.q, rng=np.random.default_rng(22), tool=scene.tool)
    robot.gripper.activate()
    cid = scene.component.id
    state = 3
    for expected in (4, 5):
        robot.zero_ft_sensor()
        p0 = np.array(robot.arm.pl)
        ctx = ActuationContext(robot=robot, component=scene.component, ctype=ct, action="rotate",
                               args={"detents": 1}, state=state, approach=ct.approach(scene.component, "rotate", {}),
                               supervisor=Supervisor(Limits(30.0, 2.0, p0 - 0.5, p0 + 0.5)), recorder=Recorder())
        ctx.last = robot.state()
        ct.actuate(ctx)
        truth = robot.ground_truth(cid, "rotate", {"detents": 1}, state)
        assert truth["label"] == 1 and truth["final_state"] == expected
        state = expected


def test_gripper_has_a_finite_speed_and_detects_a_held_knob():
    ct = get_plugins().component_types["knob"]
    sc = ct.sim_scenario(np.random.default_rng(2), target_class=1)
    scene = scene_for(ct, sc, np.random.default_rng(3))
    robot = SimRobot([scene.component], scene.q, rng=np.random.default_rng(4), tool=scene.tool)
    robot.gripper.activate()
    t0 = robot.t
    robot.gripper.move(1.0, 0.5, 0.3)
    assert robot.gripper.object_detected()
    width = 2 * robot.mechanisms[scene.component.id].radius
    assert robot.gripper.position() == pytest.approx(1.0 - width / 0.05, abs=0.03)
    assert robot.t - t0 > 0.05
    robot.gripper.move(0.0, 1.0, 0.3)
    assert robot.gripper.position() == 0.0 and not robot.gripper.object_detected()
    with pytest.raises(ValueError):
        robot.gripper.move(1.5)


@pytest.mark.parametrize("fault,codes", [
    ("protective_stop", {"safety_stop"}),
    ("connection_loss", {"connection_lost"}),
    ("nan_samples", {"nan_sample"}),
    # the saturated channel sits at the range edge (50 N), above every force limit: the supervisor's force check
    # speaks first unless the saturation check is moved before it
    ("ft_saturation", {"ft_saturation", "force_limit"}),
])
def test_robot_level_faults_make_the_real_supervisor_trip(fault, codes):
    ct = get_plugins().component_types["button"]
    rng = np.random.default_rng(11)
    scene = make_scene(ct, rng, fault=None, intent_class=1)
    robot = SimRobot([scene.component], scene.q, rng=np.random.default_rng(12), tool=scene.tool)
    robot.zero_ft_sensor()
    robot.set_fault(scene.component.id, fault)
    p0 = np.array(robot.arm.pl)
    ctx = ActuationContext(robot=robot, component=scene.component, ctype=ct, action="press", args=scene.args,
                           state=scene.state, approach=ct.approach(scene.component, "press", {}),
                           supervisor=Supervisor(Limits(45.0, 5.0, p0 - 0.5, p0 + 0.5)), recorder=Recorder())
    ctx.last = robot.state()
    with pytest.raises(RobotFault) as exc:
        ct.actuate(ctx)
    assert exc.value.code in codes
    assert 50 < len(ctx.recorder) < 1000  # mid-action, with the partial recording kept
    s = ctx.last
    if fault == "protective_stop":
        assert s.safety_mode == SAFETY_PROTECTIVE_STOP and not robot.ready()
    elif fault == "connection_loss":
        assert not s.connected
    elif fault == "nan_samples":
        assert np.isnan(s.tcp_force).all()
    else:
        assert np.max(np.abs(s.tcp_force[:3])) == pytest.approx(50.0)
    robot.stop()  # never raises, also after a fault


def test_same_seed_same_bytes_other_seed_other_bytes():
    a = simulate_one("button", 5, 2, 8, True).to_bytes()
    b = simulate_one("button", 5, 2, 8, True).to_bytes()
    c = simulate_one("button", 6, 2, 8, True).to_bytes()
    assert a == b
    assert a != c


def test_cockpit_robot_is_reproducible_from_its_seed(cockpit):
    def run(seed):
        robot = make_sim("sim", cockpit=cockpit, seed=seed)
        return np.array([cycle(robot).tcp_force for _ in range(50)])

    np.testing.assert_array_equal(run(4), run(4))
    assert not np.array_equal(run(4), run(5))
