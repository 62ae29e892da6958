"""Contract of the ur backend with ur_rtde: which calls, in which order, with which arguments (on the fakes)."""

from __future__ import annotations

import numpy as np
import pytest

from arto_exec.errors import RobotFault
from arto_exec.motion import stream_trajectory
from arto_exec.robot.supervisor import PROTECTIVE_STOP_ADVICE
from fakes.cell import APPROACH_DQ, HOST, free_supervisor, make_cell, run_step, smooth_move

STOPS = {"forceModeStop", "servoStop"}


def collapse(names):
    """Consecutive repeats folded: ['servoJ', 'servoJ', 'x'] -> ['servoJ*', 'x']."""
    out: list[str] = []
    for n in names:
        if out and out[-1].rstrip("*") == n:
            out[-1] = n + "*"
        else:
            out.append(n)
    return out


def test_approach_press_retract_sends_the_calls_in_the_documented_order():
    cell = make_cell()
    res = run_step(cell)
    assert res.error is None
    cell.robot.close()
    seq = collapse(n for n in cell.fake.commands() if n != "kickWatchdog")
    assert seq == [
        "__init__", "setWatchdog", "setTcp", "setPayload",  # connect: watchdog armed, then TCP and payload
        "servoJ*", "servoStop",  # streamed approach, ended with servoStop
        "zeroFtSensor",  # at rest, after the payload
        # the press: the program's own forceModeStop, then the sequencer's in its finally
        "forceModeSetDamping", "forceModeSetGainScaling", "forceMode*", "forceModeStop*",
        "servoJ*", "servoStop",  # retract
        "forceModeStop", "servoStop", "stopScript",  # close
    ]
    log = cell.fake.log("control")
    ctor = next(a for n, a in log if n == "__init__")
    assert ctor[:2] == (HOST, 500.0)
    assert next(a for n, a in log if n == "setWatchdog") == (10.0,)
    assert next(a for n, a in log if n == "setTcp") == ([0.0, 0.0, 0.2, 0.0, 0.0, 0.0],)
    assert next(a for n, a in log if n == "setPayload") == (1.1, [0.0, 0.0, 0.055])
    assert next(a for n, a in log if n == "forceModeSetDamping") == (0.005,)
    assert next(a for n, a in log if n == "forceModeSetGainScaling") == (1.0,)


def test_servoj_is_inside_initperiod_waitperiod_with_the_documented_arguments():
    cell = make_cell()
    run_step(cell)
    log = cell.fake.log("control")
    servo = [i for i, (n, _) in enumerate(log) if n == "servoJ"]
    assert len(servo) == 2 * (400 + 50)  # approach and retract, each with its 50 settle cycles
    for i in servo:
        brackets = [n for n, _ in log[:i] if n in ("initPeriod", "waitPeriod")]
        assert brackets[-1] == "initPeriod"
        after = next(n for n, _ in log[i + 1:] if n in ("initPeriod", "waitPeriod"))
        assert after == "waitPeriod"
        q, v, a, t, lookahead, gain = log[i][1]
        assert (v, a, t, lookahead, gain) == (0.0, 0.0, 0.002, 0.1, 300.0)
        assert len(q) == 6 and all(isinstance(x, float) for x in q)


def test_force_mode_gets_the_component_frame_ints_and_type_2_after_damping():
    cell = make_cell()
    res = run_step(cell)
    log = cell.fake.log("control")
    names = [n for n, _ in log]
    first_fm = names.index("forceMode")
    assert names.index("forceModeSetDamping") < first_fm and names.index("forceModeSetGainScaling") < first_fm
    assert names.index("zeroFtSensor") > names.index("setPayload")
    frame, sel, wrench, kind, limits = log[first_fm][1]
    assert np.allclose(frame, res.ctx.task_frame)
    assert sel == [0, 0, 1, 0, 0, 0] and all(type(v) is int for v in sel)
    assert kind == 2 and wrench[2] == -10.0
    # the press really pressed: the base-frame reaction along the button normal reached the commanded force
    assert res.ctx.notes["peak_force_n"] > 9.0


def test_zero_ft_sensor_happens_at_rest_and_removes_the_bias():
    cell = make_cell()
    robot, fake = cell.robot, cell.fake
    before = np.linalg.norm(robot.state().tcp_force[:3])
    stream_trajectory(robot, smooth_move(robot.state().q, APPROACH_DQ), free_supervisor(cell))
    robot.zero_ft_sensor()
    assert np.max(np.abs(fake.qd)) < 1e-9  # the fake arm was at rest when the sensor was zeroed
    stream_trajectory(robot, smooth_move(robot.state().q, np.zeros(6), n=10), free_supervisor(cell))
    assert before > 2.0 and np.linalg.norm(robot.state().tcp_force[:3]) < 0.5


def test_watchdog_is_kicked_every_cycle():
    cell = make_cell()
    run_step(cell)
    names = [n for n, _ in cell.fake.log("control")]
    assert names.count("kickWatchdog") == names.count("waitPeriod") > 1000
    for i, n in enumerate(names):
        if n == "waitPeriod":
            assert "kickWatchdog" in names[i - 3:i]


def test_force_mode_stop_and_servo_stop_on_an_exception_in_the_program():
    cell = make_cell()

    def buggy(ctx):
        for k in range(30):
            ctx.force_mode([0, 0, 1, 0, 0, 0], [0, 0, -10.0, 0, 0, 0], [0.01, 0.01, 0.02, 0.1, 0.1, 0.1])
            ctx.cycle()
        raise ZeroDivisionError("bug in the program")

    with pytest.raises(ZeroDivisionError):
        run_step(cell, buggy)
    cmds = cell.fake.commands()
    last_fm = max(i for i, n in enumerate(cmds) if n == "forceMode")
    assert "forceModeStop" in cmds[last_fm:]
    assert cell.fake.force is None


def test_ctrl_c_during_wait_period_stops_the_robot_before_it_propagates():
    cell = make_cell()
    robot, fake = cell.robot, cell.fake
    fake.inject("interrupt", after_cycles=100)
    mark = len(fake.calls)
    with pytest.raises(KeyboardInterrupt):  # nobody above the backend cleans up here
        stream_trajectory(robot, smooth_move(robot.state().q, APPROACH_DQ), free_supervisor(cell))
    after = fake.commands(since=fake.applied[0][1])
    assert after == ["forceModeStop", "servoStop"]
    assert fake.servo_target is None
    assert len([n for n in fake.commands(since=mark) if n == "servoJ"]) == 100


def test_ctrl_c_during_the_press_stops_force_mode():
    cell = make_cell()
    cell.fake.inject("interrupt", after_cycles=450 + 40)  # approach (400 + 50 settle), then 40 cycles of pressing
    with pytest.raises(KeyboardInterrupt):
        run_step(cell)
    after = cell.fake.commands(since=cell.fake.applied[0][1])
    assert after[:2] == ["forceModeStop", "servoStop"] and "forceMode" not in after and "servoJ" not in after
    assert cell.fake.force is None


def test_no_command_after_a_protective_stop_except_the_stops():
    cell = make_cell()
    robot, fake = cell.robot, cell.fake
    fake.inject("protective_stop", after_cycles=450 + 30)
    res = run_step(cell)
    assert res.error is not None and res.error.code == "safety_stop"
    assert PROTECTIVE_STOP_ADVICE in res.error.reason
    # the program and the sequencer try again: refused without reaching the robot
    with pytest.raises(RobotFault):
        robot.servo_j(robot.state().q)
    with pytest.raises(RobotFault):
        robot.force_mode([0.0] * 6, [0, 0, 1, 0, 0, 0], [0, 0, -5.0, 0, 0, 0], 2, [0.1] * 6)
    with pytest.raises(RobotFault):
        robot.zero_ft_sensor()
    with pytest.raises(RobotFault):
        robot.init_period()
    assert not robot.ready()
    after = fake.commands(since=fake.applied[0][1])
    assert set(after) <= STOPS and after, after
    assert "kickWatchdog" not in after


def test_unlock_is_refused_for_5_s_and_never_resumes_motion():
    cell = make_cell()
    robot, fake = cell.robot, cell.fake
    fake.inject("protective_stop", after_cycles=450 + 10)
    assert run_step(cell).error.code == "safety_stop"
    with pytest.raises(RobotFault, match="refuses to unlock.*within 5 s"):
        robot.unlock_protective_stop()
    assert "unlockProtectiveStop" not in [n for n, _ in fake.log("dashboard")]
    fake.advance(5.1)
    robot.unlock_protective_stop()
    assert fake.safety_mode == 1
    with pytest.raises(RobotFault):  # still latched: only a new connect() (the operator re-running) moves again
        robot.servo_j(robot.state().q)
    assert "servoJ" not in fake.commands(since=fake.applied[0][1])


def test_connect_retries_a_bounded_number_of_times_then_connects():
    cell = make_cell(connect=False, fake_kw={"refuse_receive": 2, "refuse_control": 1})
    cell.robot.connect()
    assert cell.fake.attempts["receive"] == 3 and cell.fake.attempts["control"] == 2
    assert cell.sleeps == [2.0, 2.0, 2.0]
    assert cell.robot.ready()


def test_connect_gives_up_with_a_clear_error_and_uploads_nothing():
    cell = make_cell(connect=False, fake_kw={"refuse_receive": 99}, connect_attempts=4)
    with pytest.raises(RobotFault) as exc:
        cell.robot.connect()
    assert exc.value.code == "connect_failed"
    msg = exc.value.reason
    assert HOST in msg and "after 4 attempts" in msg and "Could not connect" in msg and "Remote Control" in msg
    assert cell.fake.attempts["receive"] == 4 and cell.fake.attempts["control"] == 0
    assert len(cell.sleeps) == 3


@pytest.mark.parametrize("fake_kw,station_kw,match", [
    ({"safety_mode": 3}, {}, "protective stop; clear the cause"),
    ({"safety_mode": 7}, {}, "robot emergency stop; release the emergency stop"),
    ({"serial": "20190000999"}, {"serial_number": "20235500001"}, "serial number 20190000999"),
    ({"model": "UR10"}, {}, "is a UR10"),
    ({"version": "URSoftware 3.15.7.106331 (Aug 02 2021)"}, {}, "CB-series"),
])
def test_connect_refuses_a_robot_it_must_not_drive(fake_kw, station_kw, match):
    cell = make_cell(connect=False, fake_kw=fake_kw, **station_kw)
    with pytest.raises(RobotFault, match=match):
        cell.robot.connect()
    assert cell.fake.attempts["control"] == 0  # no control script uploaded into that robot


def test_dashboard_is_optional_and_info_says_so():
    cell = make_cell(fake_kw={"dashboard_up": False})
    info = cell.robot.info()
    assert info["serial_number"] is None and info["dashboard"].startswith("unavailable")
    assert cell.robot.ready()
    full = make_cell().robot.info()
    assert full["serial_number"] == "20235500001" and full["controller_version"].startswith("URSoftware 5")
    assert full["payload_kg"] == 1.1 and full["tcp_offset"] == (0.0, 0.0, 0.2, 0.0, 0.0, 0.0)


def test_connection_loss_raises_and_nothing_is_sent_over_the_dead_link():
    cell = make_cell()
    robot, fake = cell.robot, cell.fake
    fake.inject("connection_loss", after_cycles=120)
    with pytest.raises(RobotFault) as exc:
        stream_trajectory(robot, smooth_move(robot.state().q, APPROACH_DQ), free_supervisor(cell))
    assert exc.value.code == "connection_lost" and "watchdog" in exc.value.reason
    robot.stop()
    robot.force_mode_stop()
    assert fake.commands(since=fake.applied[0][1]) == []  # ur_rtde would reconnect from inside any command
    assert not robot.ready()


def test_a_frozen_data_stream_is_a_connection_loss():
    cell = make_cell()
    robot, fake = cell.robot, cell.fake
    fake.inject("stale", after_cycles=5, n=1000)  # packages stop arriving, isConnected() still says yes
    with pytest.raises(RobotFault, match="no new sample") as exc:
        stream_trajectory(robot, smooth_move(robot.state().q, APPROACH_DQ), free_supervisor(cell))
    assert exc.value.code == "connection_lost"
    assert fake.cycles < 5 + 30


def test_tcp_force_is_passed_through_in_base_frame():
    cell = make_cell()
    s = cell.robot.state()
    assert np.array_equal(s.tcp_force, np.array(cell.fake.pkg["force"]))
    assert np.array_equal(s.tcp_pose, np.array(cell.fake.pkg["tcp"]))
    assert s.t == cell.fake.pkg["timestamp"] and s.program_running and s.safety_mode == 1
