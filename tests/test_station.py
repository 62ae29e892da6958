"""Station files: the example loads, every problem is one line with file:line, the TCP must agree with planning."""

from __future__ import annotations

from pathlib import Path

import pytest

from arto_exec.errors import InputError
from arto_exec.robot.station import Station, load_station
from fakes.cell import cockpit

EXAMPLE = Path(__file__).resolve().parents[1] / "procedures" / "stations" / "example_station.yaml"


def write(tmp_path, text: str) -> Path:
    p = tmp_path / "station.yaml"
    p.write_text(text)
    return p


def example_text() -> str:
    return EXAMPLE.read_text()


def test_example_station_loads_and_matches_the_demo_cockpit():
    st = load_station(EXAMPLE)
    assert st.host == "192.168.1.10" and st.tcp_offset == (0.0, 0.0, 0.2, 0.0, 0.0, 0.0)
    assert st.payload_kg == 1.1 and st.max_force_n == 40.0 and isinstance(st.servo_gain, float)
    assert st.gripper == "hande" and st.gripper_port == 63352
    assert st.check_cockpit(cockpit()) == []


def problems(tmp_path, text: str) -> list[str]:
    with pytest.raises(InputError) as exc:
        load_station(write(tmp_path, text))
    return [str(p) for p in exc.value.problems]


def line_of(text: str, needle: str) -> int:
    return next(i for i, line in enumerate(text.splitlines(), 1) if needle in line)


@pytest.mark.parametrize("old,new,field,words", [
    ("servo_lookahead_s: 0.1 ", "servo_lookahead_s: 0.5 ", "motion.servo_lookahead_s", "must be <= 0.2"),
    ("servo_gain: 300 ", "servo_gain: 50 ", "motion.servo_gain", "must be >= 100"),
    ("gain_scaling: 1.0 ", "gain_scaling: 1.5 ", "force.gain_scaling", "must be <= 1"),
    ("max_force_n: 40 ", "max_force_n: 80 ", "force.max_force_n", "must be <= 50"),
    ("payload_kg: 1.10 ", "payload_kg: 7 ", "tool.payload_kg", "must be <= 5"),
    ("speed_factor: 0.25 ", "speed_factor: 0 ", "motion.speed_factor", "must be > 0"),
    ("watchdog_min_hz: 10 ", "watchdog_min_hz: 600 ", "connection.watchdog_min_hz", "must be <= 250"),
    ("  port: 63352", "  port: 63352\n  colour: red", "gripper.colour", "unknown field 'colour'"),
    ("tcp_offset: [0.0, 0.0, 0.200, 0.0, 0.0, 0.0]", "tcp_offset: [0.0, 0.0, 0.2]", "tool.tcp_offset",
     "needs at least 6"),
])
def test_each_problem_is_one_line_with_its_position(tmp_path, old, new, field, words):
    text = example_text()
    assert old in text
    bad = text.replace(old, new)
    (msg,) = problems(tmp_path, bad)
    key = field.split(".")[-1]
    assert f":{line_of(bad, key + ':')}:" in msg and f" {field}: " in msg and words in msg, msg


def test_missing_payload_is_reported(tmp_path):
    text = "\n".join(line for line in example_text().splitlines() if "payload_kg" not in line)
    (msg,) = problems(tmp_path, text)
    assert "tool: missing required field 'payload_kg'" in msg


def test_duplicate_keys_and_bad_yaml_are_errors(tmp_path):
    (msg,) = problems(tmp_path, example_text().replace("  model: UR5e", "  model: UR5e\n  model: UR5e"))
    assert "duplicate key 'model'" in msg
    (msg,) = problems(tmp_path, "schema_version: 1\nid: [unclosed\n")
    assert "YAML syntax error" in msg


def test_tcp_must_agree_with_the_cockpit_the_planner_uses(tmp_path):
    cp = cockpit()
    off = load_station(write(tmp_path, example_text().replace("[0.0, 0.0, 0.200, 0.0, 0.0, 0.0]",
                                                              "[0.0, 0.0, 0.215, 0.0, 0.0, 0.0]")))
    (p,) = off.check_cockpit(cp)
    assert "TCP z 0.215 m differs" in str(p) and p.line == line_of(example_text(), "tcp_offset:")
    rotated = load_station(write(tmp_path, example_text().replace("[0.0, 0.0, 0.200, 0.0, 0.0, 0.0]",
                                                                  "[0.0, 0.0, 0.2, 0.0, 0.0, 1.57]")))
    assert "straight along the flange z" in str(rotated.check_cockpit(cp)[0])


def test_programmatic_station_is_checked_too():
    with pytest.raises(ValueError, match="max_force_n"):
        Station(max_force_n=70.0)
    with pytest.raises(ValueError, match="payload_kg"):
        Station(payload_kg=0.0)
