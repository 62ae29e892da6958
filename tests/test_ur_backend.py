"""The ``ur`` backend factory: URL, station file, refusals that keep a real robot from moving on bad input."""

from __future__ import annotations

from pathlib import Path

import pytest

import dataclasses

from arto_exec.errors import InputError, RobotFault
from arto_exec.plugins import get_plugins
from arto_exec.robot.hande import HandE
from arto_exec.robot.protocol import Robot
from arto_exec.robot.station import load_station
from arto_exec.robot.ur import URRobot, make_ur, parse_ur_url
from fakes.cell import cockpit

EXAMPLE = Path(__file__).resolve().parents[1] / "procedures" / "stations" / "example_station.yaml"


def test_url_with_a_station_gives_an_unconnected_robot():
    robot = get_plugins().backends["ur"](f"ur://192.168.1.10?station={EXAMPLE}", cockpit=cockpit(), seed=0,
                                         faults={}, station=None)
    assert isinstance(robot, URRobot) and isinstance(robot, Robot)
    assert robot.backend == "ur" and robot.host == "192.168.1.10"
    assert isinstance(robot.gripper, HandE) and robot.gripper.port == 63352
    assert robot.station.id == "example-ur5e-hande" and robot.fault is None
    assert robot.servo_lookahead_s == 0.1 and robot.servo_gain == 300.0


def test_fault_injection_is_refused_on_a_real_robot():
    with pytest.raises(InputError, match="fault injection is refused on a real robot"):
        make_ur(f"ur://192.168.1.10?station={EXAMPLE}", cockpit=None, seed=0, faults={"s1": "stuck"}, station=None)


def test_a_real_robot_needs_a_station_file():
    with pytest.raises(InputError, match="needs a station file"):
        make_ur("ur://192.168.1.10", cockpit=None, seed=0, faults={}, station=None)


def test_station_host_must_match_the_url():
    with pytest.raises(InputError) as exc:
        make_ur("ur://192.168.1.11", cockpit=None, seed=0, faults={}, station=EXAMPLE)
    (p,) = exc.value.problems
    assert p.file == str(EXAMPLE) and p.line > 0 and p.field == "robot.host" and "192.168.1.11" in p.message


def test_station_tcp_is_checked_against_the_cockpit(tmp_path):
    other = tmp_path / "s.yaml"
    other.write_text(EXAMPLE.read_text().replace("0.200", "0.180"))
    with pytest.raises(InputError, match="differs from the cockpit"):
        make_ur(f"ur://192.168.1.10?station={other}", cockpit=cockpit(), seed=0, faults={}, station=None)


@pytest.mark.parametrize("url", ["ur://", "ur://host/path", "ur://host:30004", "ur://host?speed=1", "sim://host",
                                 "ur://h?station=a&station=b"])
def test_malformed_urls_are_input_errors(url):
    with pytest.raises(InputError):
        parse_ur_url(url)


def test_station_given_twice_is_an_error():
    with pytest.raises(InputError, match="station given twice"):
        make_ur(f"ur://192.168.1.10?station={EXAMPLE}", cockpit=None, seed=0, faults={}, station=EXAMPLE)


def test_a_station_without_gripper_refuses_gripper_actions():
    st = dataclasses.replace(load_station(EXAMPLE), gripper="none")
    robot = make_ur("ur://192.168.1.10", cockpit=None, seed=0, faults={}, station=st)
    with pytest.raises(RobotFault, match="no gripper"):
        robot.gripper.move(0.5)
