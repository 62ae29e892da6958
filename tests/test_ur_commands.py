"""What the ur backend refuses before it reaches the robot, its loop timing statistics and the watchdog keep-alive."""

from __future__ import annotations

import threading

import numpy as np
import pytest

from arto_exec.errors import RobotFault
from arto_exec.motion import stream_trajectory
from arto_exec.robot.station import Station
from fakes.cell import APPROACH_DQ, free_supervisor, make_cell, smooth_move

FRAME = [-0.46, 0.694, 0.08, 0.0, 2.2214, -2.2214]
SEL = [0, 0, 1, 0, 0, 0]
LIM = [0.01, 0.01, 0.02, 0.1, 0.1, 0.1]


def sent(cell, name: str, since: int = 0) -> int:
    return cell.fake.commands(since=since).count(name)


# ---- servoJ -------------------------------------------------------------------------------------------------------
def test_a_first_target_away_from_the_arm_is_refused_unsent():
    cell = make_cell()
    q = cell.robot.state().q
    with pytest.raises(RobotFault, match="first target of a stream") as exc:
        cell.robot.servo_j(q + np.array([0, 0, 0.2, 0, 0, 0]))
    assert exc.value.code == "servo_step" and sent(cell, "servoJ") == 0
    assert cell.fake.commands()[-2:] == ["forceModeStop", "servoStop"]


def test_a_trajectory_faster_than_the_station_speed_factor_is_refused_mid_stream():
    cell = make_cell(speed_factor=0.1)  # 18 deg/s
    q0 = cell.robot.state().q
    fast = smooth_move(q0, [0.3, 0, 0, 0, 0, 0], n=150)  # peak 1.57 rad/s
    with pytest.raises(RobotFault, match="above the station speed factor 0.1"):
        stream_trajectory(cell.robot, fast, free_supervisor(cell))
    steps = np.max(np.abs(np.diff(fast, axis=0)), axis=1)
    allowed = int(np.argmax(steps > cell.robot.max_step_rad[0]))
    assert sent(cell, "servoJ") == allowed + 1  # every target up to the first too-fast one, not that one
    assert cell.fake.servo_target is None


def test_servoj_lookahead_and_gain_are_checked_against_the_documented_ranges():
    cell = make_cell()
    q = cell.robot.state().q
    for look, gain in ((0.02, 300.0), (0.25, 300.0), (0.1, 90.0), (0.1, 2100.0)):
        with pytest.raises(ValueError, match="documented range"):
            cell.robot.servo_j(q, look, gain)
    cell.robot.servo_j(q, 0.03, 2000.0)
    assert cell.fake.log("control")[-1][1][4:] == (0.03, 2000.0)
    with pytest.raises(ValueError, match="servo_lookahead_s"):
        Station(servo_lookahead_s=0.5)


def test_station_servo_settings_are_the_defaults():
    cell = make_cell(servo_lookahead_s=0.05, servo_gain=600.0)
    cell.robot.servo_j(cell.robot.state().q)
    assert cell.fake.log("control")[-1][1][3:] == (0.002, 0.05, 600.0)


# ---- force mode ----------------------------------------------------------------------------------------------------
def _at_rest_zeroed():
    cell = make_cell()
    cell.robot.zero_ft_sensor()
    return cell


def test_force_mode_before_zeroing_is_refused():
    cell = make_cell()
    with pytest.raises(RobotFault, match="not zeroed") as exc:
        cell.robot.force_mode(FRAME, SEL, [0, 0, -10.0, 0, 0, 0], 2, LIM)
    assert exc.value.code == "ft_not_zeroed" and sent(cell, "forceMode") == 0


def test_set_payload_requires_zeroing_again():
    cell = _at_rest_zeroed()
    cell.robot.set_payload(1.3, [0.0, 0.0, 0.06])
    assert cell.fake.payload == (1.3, [0.0, 0.0, 0.06])
    with pytest.raises(RobotFault, match="not zeroed"):
        cell.robot.force_mode(FRAME, SEL, [0, 0, -10.0, 0, 0, 0], 2, LIM)


def test_a_wrench_above_the_station_limits_is_refused_unsent():
    cell = _at_rest_zeroed()
    with pytest.raises(RobotFault, match="above the station limits 40 N") as exc:
        cell.robot.force_mode(FRAME, SEL, [0, 0, -45.0, 0, 0, 0], 2, LIM)
    assert exc.value.code == "force_limit" and sent(cell, "forceMode") == 0


@pytest.mark.parametrize("sel,kind,lim", [
    ([0, 0, 0.5, 0, 0, 0], 2, LIM),  # not a 0/1 selection
    (SEL, 4, LIM),  # no such frame type
    (SEL, 2, [0.01, 0.01, 0.5, 0.1, 0.1, 0.1]),  # compliant speed limit far too high
    (SEL, 2, [0.01, 0.01, 0.0, 0.1, 0.1, 0.1]),  # zero limit
])
def test_malformed_force_mode_commands_are_bugs_and_stop_the_robot(sel, kind, lim):
    cell = _at_rest_zeroed()
    with pytest.raises(ValueError):
        cell.robot.force_mode(FRAME, sel, [0, 0, -5.0, 0, 0, 0], kind, lim)
    assert sent(cell, "forceMode") == 0 and cell.fake.commands()[-1] == "servoStop"


def test_float_selection_is_sent_as_ints():
    cell = _at_rest_zeroed()
    cell.robot.force_mode(FRAME, [0.0, 0.0, 1.0, 0.0, 0.0, 0.0], [0, 0, -5.0, 0, 0, 0], 2.0, LIM)
    args = cell.fake.log("control")[-1][1]
    assert args[1] == [0, 0, 1, 0, 0, 0] and args[3] == 2


def test_damping_set_by_the_program_is_kept_and_set_again_for_the_next_entry():
    cell = _at_rest_zeroed()
    r = cell.robot
    r.force_mode_set_damping(0.2)
    r.force_mode(FRAME, SEL, [0, 0, -5.0, 0, 0, 0], 2, LIM)
    r.force_mode(FRAME, SEL, [0, 0, -6.0, 0, 0, 0], 2, LIM)
    r.force_mode_stop()
    r.force_mode(FRAME, SEL, [0, 0, -5.0, 0, 0, 0], 2, LIM)
    seq = [(n, a) for n, a in cell.fake.log("control") if n.startswith("forceMode")]
    assert [n for n, _ in seq] == ["forceModeSetDamping", "forceModeSetGainScaling", "forceMode", "forceMode",
                                   "forceModeStop", "forceModeSetDamping", "forceModeSetGainScaling", "forceMode"]
    assert seq[0][1] == (0.2,) and seq[5][1] == (0.005,)  # the station default on the second entry


# ---- F/T zeroing ------------------------------------------------------------------------------------------------
def test_zeroing_is_refused_while_moving_or_with_a_large_reading():
    cell = make_cell()
    robot = cell.robot
    q = robot.state().q
    t0 = robot.init_period()
    robot.servo_j(q + 0.001)
    robot.wait_period(t0)
    t0 = robot.init_period()
    robot.servo_j(q + 0.002)
    robot.wait_period(t0)
    robot.state()
    with pytest.raises(RobotFault, match="the arm is moving"):
        robot.zero_ft_sensor()
    heavy = make_cell(fake_kw={"bias": (0.0, 0.0, 24.0, 0.0, 0.0, 0.0)})
    with pytest.raises(RobotFault, match="payload .*1.1 kg.* is wrong"):
        heavy.robot.zero_ft_sensor()
    assert sent(cell, "zeroFtSensor") == 0 and sent(heavy, "zeroFtSensor") == 0


# ---- loop timing ---------------------------------------------------------------------------------------------------
def test_timing_statistics_count_overruns_stale_and_missed_samples_and_reset():
    cell = make_cell()
    robot, fake = cell.robot, cell.fake
    fake.inject("overrun", after_cycles=100, extra_s=0.0035)
    fake.inject("stale", after_cycles=200, n=2)
    stream_trajectory(robot, smooth_move(robot.state().q, APPROACH_DQ), free_supervisor(cell))
    st = robot.timing_stats()
    assert st["cycles"] == 450 and st["overruns"] == 1
    assert st["period_max_s"] == pytest.approx(0.0035 + 2 * 20e-6 + 0.0, abs=1e-6)
    assert st["stale_samples"] == 2
    assert st["missed_samples"] >= 1  # the 3.5 ms cycle skipped a controller package
    assert st["jitter_max_s"] == pytest.approx(st["period_max_s"] - 0.002)
    robot.reset_timing()
    assert robot.timing_stats()["cycles"] == 0 and robot.timing_stats()["overruns"] == 0


# ---- watchdog keep-alive ----------------------------------------------------------------------------------------
def test_keep_alive_kicks_only_between_motions():
    cell = make_cell()
    robot, fake = cell.robot, cell.fake
    assert robot.keep_alive() is True
    robot.servo_j(robot.state().q)
    assert robot.keep_alive() is False  # during motion only the 500 Hz loop may keep the controller alive
    robot.servo_stop()
    assert robot.keep_alive() is True
    fake.inject("protective_stop")
    t0 = robot.init_period()
    robot.wait_period(t0)
    robot.state()
    assert robot.keep_alive() is False


def test_without_keep_alive_the_watchdog_stops_the_program_between_steps():
    cell = make_cell()
    cell.fake.advance(0.5)  # validating a recording, no command sent
    assert cell.fake.watchdog_fired
    assert not cell.robot.ready()
    kept = make_cell()
    for _ in range(10):
        kept.fake.advance(0.05)
        assert kept.robot.keep_alive()
    assert not kept.fake.watchdog_fired and kept.robot.ready()


def test_keep_alive_thread_runs_while_connected_and_ends_with_close():
    cell = make_cell(connect=False, keepalive=True)
    robot, fake = cell.robot, cell.fake
    kicked = threading.Event()
    orig = fake._command

    def watch(name):
        if name == "kickWatchdog":
            kicked.set()
        return orig(name)

    fake._command = watch
    robot.connect()
    try:
        assert kicked.wait(5.0), "the keep-alive thread never kicked the watchdog"
    finally:
        robot.close()
    n = len(fake.calls)
    threading.Event().wait(0.1)
    assert len(fake.calls) == n
