"""On a real UR5e or URSim: run only when ARTO_UR_HOST is set (see docs/real-robot.md).

ARTO_UR_STATION names the station file (default: the example, with its host replaced by ARTO_UR_HOST). Nothing
here moves the arm unless ARTO_UR_ALLOW_MOTION=1 (then wrist 3 turns by 0.02 rad and back, slowly); the Hand-E
test needs ARTO_UR_HANDE=1 and opens/closes the gripper.
"""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path

import numpy as np
import pytest

from arto_exec.robot.station import load_station
from arto_exec.robot.supervisor import Limits, Supervisor
from arto_exec.robot.ur import URRobot

HOST = os.environ.get("ARTO_UR_HOST")
pytestmark = [pytest.mark.hardware,
              pytest.mark.skipif(not HOST, reason="no robot: set ARTO_UR_HOST to a UR5e or URSim to run")]
EXAMPLE = Path(__file__).resolve().parents[1] / "procedures" / "stations" / "example_station.yaml"


@pytest.fixture
def robot():
    path = os.environ.get("ARTO_UR_STATION")
    st = load_station(path) if path else dataclasses.replace(load_station(EXAMPLE), host=HOST)
    r = URRobot(HOST, station=st)
    r.connect()
    yield r
    r.close()


def idle_cycles(r: URRobot, n: int):
    out = []
    for _ in range(n):
        t0 = r.init_period()
        r.wait_period(t0)
        out.append(r.state())
    return out


def test_connects_and_names_the_robot(robot):
    info = robot.info()
    assert info["serial_number"] and str(info["controller_version"]).startswith("URSoftware 5")
    assert robot.ready()


def test_idle_stream_is_500_hz_with_sane_samples(robot):
    robot.reset_timing()
    states = idle_cycles(robot, 1000)
    st = robot.timing_stats()
    assert st["controller_dt_mean_s"] == pytest.approx(0.002, rel=0.02)
    assert st["missed_samples"] + st["stale_samples"] < 20, st
    for s in states:
        assert s.safety_mode in (1, 2) and s.program_running
        assert np.all(np.isfinite(s.tcp_force)) and np.all(np.isfinite(s.q))


def test_zeroing_at_rest_leaves_a_small_reading(robot):
    robot.zero_ft_sensor()
    f = np.array([np.linalg.norm(s.tcp_force[:3]) for s in idle_cycles(robot, 250)])
    assert np.median(f) < 4.0  # the UR5e F/T accuracy is about 4 N


@pytest.mark.skipif(os.environ.get("ARTO_UR_ALLOW_MOTION") != "1", reason="moves the arm: set ARTO_UR_ALLOW_MOTION=1")
def test_a_small_servo_move_tracks_and_ends_with_servo_stop(robot):
    from arto_exec.motion import stream_trajectory

    q0 = robot.state().q
    s = 0.5 - 0.5 * np.cos(np.linspace(0, np.pi, 500))
    path = q0 + np.outer(np.concatenate([s, s[::-1]]), [0, 0, 0, 0, 0, 0.02])
    big = Supervisor(Limits(30.0, 3.0, np.full(3, -2.0), np.full(3, 2.0)), what="hardware test")
    out = stream_trajectory(robot, path, big, lookahead=robot.servo_lookahead_s, gain=robot.servo_gain)
    assert out["final_error_rad"] < 0.002


@pytest.mark.skipif(os.environ.get("ARTO_UR_HANDE") != "1", reason="operates the gripper: set ARTO_UR_HANDE=1")
def test_hande_activates_and_moves(robot):
    g = robot.gripper
    g.activate()
    g.move(0.0)
    assert g.position() < 0.05
    g.move(0.3, speed=0.5, force=0.2)
    assert abs(g.position() - 0.3) < 0.05 or g.object_detected()
    g.move(0.0)
