"""Hand-E over the URCap socket, against a fake gripper server on loopback speaking the real ASCII protocol."""

from __future__ import annotations

import pytest

from arto_exec.errors import RobotFault
from arto_exec.robot.hande import HandE, fault_text
from arto_exec.robot.protocol import Gripper
from fakes.hande_server import FakeHandE, free_port


@pytest.fixture
def server():
    fakes = []

    def start(**kw):
        fake = FakeHandE(**kw)
        host, port = fake.start()
        fakes.append(fake)
        return fake, HandE(host, port, timeout=1.0, activation_timeout=2.0, move_timeout=2.0, poll_s=0.005)

    yield start
    for f in fakes:
        f.stop()


def test_slow_activation_is_waited_for_until_sta_3(server):
    fake, g = server(activation_s=0.3)
    assert isinstance(g, Gripper)
    g.activate()
    assert g.status()["STA"] == 3
    polls = [r for r in fake.requests if r == "GET STA"]
    assert len(polls) > 3  # it really waited through STA 1
    assert fake.requests.index("SET ACT 0 ATR 0") < fake.requests.index("SET ACT 1")


def test_activation_that_never_completes_is_a_timeout(server):
    fake, g = server(activation_s=1e9)
    g.activation_timeout = 0.3
    with pytest.raises(RobotFault, match=r"no activation \(STA 3\) within 0.3 s") as exc:
        g.activate()
    assert exc.value.code == "gripper"


@pytest.mark.parametrize("newline", [False, True])
def test_move_sends_one_combined_set_and_waits_for_the_fingers(server, newline):
    fake, g = server(newline=newline)
    g.activate()
    g.move(0.5, speed=1.0, force=0.2)
    assert "SET POS 128 SPE 255 FOR 51 GTO 1" in fake.requests
    assert g.position() == pytest.approx(128 / 255)
    assert not g.object_detected()
    g.move(0.0)
    assert g.position() == 0.0


def test_an_object_stops_the_fingers_and_is_detected(server):
    fake, g = server(object_at=150)
    g.activate()
    g.move(1.0, speed=0.5, force=0.5)
    assert g.object_detected()
    assert g.position() == pytest.approx(150 / 255)
    g.move(0.0)
    assert not g.object_detected()


@pytest.mark.parametrize("fmt", ["{:02d}", "{:02X}"])  # decimal or hex spelling of the code: both read 0x0E
def test_a_fault_code_is_a_robot_fault_that_names_it(server, fmt):
    fake, g = server(fault_on_move=0x0E, flt_format=fmt)
    g.activate()
    with pytest.raises(RobotFault, match="Hand-E fault 0x0E: overcurrent triggered"):
        g.move(1.0)
    assert g.fault() == 0x0E
    fake.fault_on_move = None
    g.activate()  # the reset clears the fault
    assert g.fault() == 0


def test_move_before_activation_is_refused(server):
    _, g = server()
    with pytest.raises(RobotFault, match="not activated"):
        g.move(0.5)


def test_out_of_range_fractions_are_bugs(server):
    _, g = server()
    with pytest.raises(ValueError, match="position"):
        g.move(1.5)


def test_a_silent_gripper_is_a_timeout_and_a_missing_one_a_clear_error(server):
    fake, g = server()
    fake.silent = True
    g.timeout = 0.2
    with pytest.raises(RobotFault, match="did not answer 'GET STA' within 0.2 s"):
        g.get("STA")
    nobody = HandE("127.0.0.1", free_port(), timeout=0.5)
    with pytest.raises(RobotFault, match="does not accept a connection.*Robotiq URCap"):
        nobody.activate()


def test_fault_text_for_unknown_codes():
    assert fault_text(0x0D).startswith("Hand-E fault 0x0D: activation fault")
    assert "unknown fault code" in fault_text(0x42)
