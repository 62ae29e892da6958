"""The station file: what is true of one physical robot cell and must be right before a real UR5e moves.

Host, payload, TCP offset, tool, speed factor, force limits, servo lookahead/gain, force-mode damping/gain scaling
and the RTDE watchdog, in a YAML file (``procedures/stations/example_station.yaml``). Errors are one line each with
``file:line:column`` like the procedure and cockpit files.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from ..errors import InputError, InputProblem
from ..procedure.load import _schema_problems, type_name
from ..procedure.yamlsource import YamlDoc, load_yaml

# Documented ranges (ur_rtde 1.6.5 / UR5e), shared by the schema and by the backend's per-call checks.
SERVO_LOOKAHEAD_RANGE = (0.03, 0.2)  # s, servoJ lookahead_time
SERVO_GAIN_RANGE = (100.0, 2000.0)  # servoJ gain
DAMPING_RANGE = (0.0, 1.0)  # forceModeSetDamping
GAIN_SCALING_RANGE = (0.0, 1.0)  # forceModeSetGainScaling accepts 0..2; above 1 force mode can go unstable on hard panels
PAYLOAD_MAX_KG = 5.0  # UR5e rated payload
FT_FORCE_RANGE_N = 50.0  # the UR5e F/T sensor range: a force limit above it cannot be measured
FT_TORQUE_RANGE_NM = 10.0
WATCHDOG_RANGE_HZ = (1.0, 250.0)  # below the 500 Hz cycle, so one late cycle is not a stop
TCP_PLANNING_TOL_M = 0.001  # the planner's TCP (cockpit robot.tcp_offset_m) must match the controller's

VEC3 = {"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3}


def _rng(lo: float, hi: float, desc: str, *, exclusive_min: bool = False) -> dict[str, Any]:
    low = {"exclusiveMinimum": lo} if exclusive_min else {"minimum": lo}
    return {"type": "number", **low, "maximum": hi, "description": desc}


STATION_SCHEMA: dict[str, Any] = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "$id": "https://arto-exec.org/schema/station-1.json",
    "title": "arto-exec station (one real UR5e cell)",
    "type": "object",
    "additionalProperties": False,
    "required": ["schema_version", "id", "robot", "tool", "motion", "force"],
    "properties": {
        "schema_version": {"const": 1},
        "id": {"type": "string", "pattern": r"^[A-Za-z][A-Za-z0-9_.\-]*$", "maxLength": 64},
        "description": {"type": "string"},
        "robot": {
            "type": "object",
            "additionalProperties": False,
            "properties": {
                "host": {"type": "string", "pattern": r"^[A-Za-z0-9]([A-Za-z0-9.\-]*[A-Za-z0-9])?$", "maxLength": 253,
                         "description": "controller hostname or IPv4 address (the URL's host must match)"},
                "model": {"enum": ["UR5e"]},
                "serial_number": {"type": "string", "minLength": 1,
                                  "description": "refuse to run when the dashboard reports another arm"},
            },
        },
        "tool": {
            "type": "object",
            "additionalProperties": False,
            "required": ["tcp_offset", "payload_kg", "payload_cog_m"],
            "properties": {
                "name": {"type": "string"},
                "tcp_offset": {"type": "array", "items": {"type": "number"}, "minItems": 6, "maxItems": 6,
                               "description": "flange to TCP pose [x, y, z, rx, ry, rz] (m, rotation vector)"},
                "payload_kg": _rng(0.0, PAYLOAD_MAX_KG, "gripper + finger tool mass", exclusive_min=True),
                "payload_cog_m": {**VEC3, "description": "centre of gravity in the flange frame"},
            },
        },
        "gripper": {
            "type": "object",
            "additionalProperties": False,
            "properties": {
                "type": {"enum": ["hande", "none"]},
                "port": {"type": "integer", "minimum": 1, "maximum": 65535},
                "timeout_s": _rng(0.0, 30.0, "reply timeout of the URCap socket", exclusive_min=True),
                "activation_timeout_s": _rng(0.0, 60.0, "activation must reach STA 3 within this",
                                             exclusive_min=True),
                "move_timeout_s": _rng(0.0, 60.0, "a move must end (OBJ != 0) within this", exclusive_min=True),
            },
        },
        "motion": {
            "type": "object",
            "additionalProperties": False,
            "required": ["speed_factor"],
            "properties": {
                "speed_factor": _rng(0.0, 1.0, "ceiling on the fraction of the joint speed limit",
                                     exclusive_min=True),
                "servo_lookahead_s": _rng(*SERVO_LOOKAHEAD_RANGE, "servoJ lookahead_time"),
                "servo_gain": _rng(*SERVO_GAIN_RANGE, "servoJ gain"),
            },
        },
        "force": {
            "type": "object",
            "additionalProperties": False,
            "required": ["max_force_n"],
            "properties": {
                "max_force_n": _rng(0.0, FT_FORCE_RANGE_N, "station ceiling on commanded and measured force",
                                    exclusive_min=True),
                "max_torque_nm": _rng(0.0, FT_TORQUE_RANGE_NM, "station ceiling on torque", exclusive_min=True),
                "damping": _rng(*DAMPING_RANGE, "forceModeSetDamping"),
                "gain_scaling": _rng(*GAIN_SCALING_RANGE, "forceModeSetGainScaling"),
            },
        },
        "connection": {
            "type": "object",
            "additionalProperties": False,
            "properties": {
                "watchdog_min_hz": _rng(*WATCHDOG_RANGE_HZ, "setWatchdog minimum frequency"),
                "connect_attempts": {"type": "integer", "minimum": 1, "maximum": 10},
                "connect_retry_s": _rng(0.0, 30.0, "pause between connection attempts"),
            },
        },
    },
}


@dataclass(frozen=True)
class Station:
    """One robot cell. ``tcp_offset``/``payload_kg`` None means: keep what the controller's installation has."""

    id: str = "unconfigured"
    host: str | None = None
    serial_number: str | None = None
    tool: str = ""
    tcp_offset: tuple[float, ...] | None = None
    payload_kg: float | None = None
    payload_cog_m: tuple[float, float, float] | None = None
    speed_factor: float = 0.25
    max_force_n: float = 40.0
    max_torque_nm: float = 3.0
    force_damping: float = 0.005
    force_gain_scaling: float = 1.0
    servo_lookahead_s: float = 0.1
    servo_gain: float = 300.0
    watchdog_min_hz: float = 10.0
    connect_attempts: int = 3
    connect_retry_s: float = 2.0
    gripper: str = "hande"
    gripper_port: int = 63352
    gripper_timeout_s: float = 2.0
    gripper_activation_timeout_s: float = 10.0
    gripper_move_timeout_s: float = 5.0
    file: str | None = None
    doc: YamlDoc | None = field(default=None, compare=False, repr=False)

    def __post_init__(self) -> None:
        for name, (lo, hi) in (("servo_lookahead_s", SERVO_LOOKAHEAD_RANGE), ("servo_gain", SERVO_GAIN_RANGE),
                               ("force_damping", DAMPING_RANGE), ("force_gain_scaling", GAIN_SCALING_RANGE),
                               ("watchdog_min_hz", WATCHDOG_RANGE_HZ), ("speed_factor", (1e-6, 1.0)),
                               ("max_force_n", (1e-6, FT_FORCE_RANGE_N)),
                               ("max_torque_nm", (1e-6, FT_TORQUE_RANGE_NM))):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and lo <= v <= hi):
                raise ValueError(f"station {name} = {v!r} is outside [{lo:g}, {hi:g}]")
        if self.payload_kg is not None and not 0.0 < self.payload_kg <= PAYLOAD_MAX_KG:
            raise ValueError(f"station payload_kg = {self.payload_kg!r} is outside (0, {PAYLOAD_MAX_KG:g}]")
        if self.connect_attempts < 1:
            raise ValueError("station connect_attempts must be at least 1")

    def problem(self, path: tuple, message: str) -> InputProblem:
        if self.doc is not None:
            return self.doc.problem(path, message)
        return InputProblem(self.file or "(station)", 0, 0, ".".join(map(str, path)), message)

    def check_cockpit(self, cockpit: Any) -> list[InputProblem]:
        """The planner models the TCP as ``cockpit.robot.tcp_offset_m`` along the flange z; the controller must agree."""
        if self.tcp_offset is None:
            return []
        x, y, z, rx, ry, rz = self.tcp_offset
        where = ("tool", "tcp_offset")
        if max(abs(x), abs(y), abs(rx), abs(ry), abs(rz)) > 1e-6:
            return [self.problem(where, "the planner models the TCP straight along the flange z axis: x, y and the "
                                        "rotation must be 0")]
        want = float(cockpit.tcp_offset_m)
        if abs(z - want) > TCP_PLANNING_TOL_M:
            return [self.problem(where, f"TCP z {z:g} m differs from the cockpit's robot.tcp_offset_m {want:g} m "
                                        f"({cockpit.file}): planning and the controller would disagree")]
        return []

    def describe(self) -> dict[str, Any]:
        """JSON-friendly summary for the run log and the report."""
        d = asdict(self)
        d.pop("doc")
        return d


# YAML path -> Station field
_FIELDS: dict[tuple[str, str], str] = {
    ("robot", "host"): "host", ("robot", "serial_number"): "serial_number",
    ("tool", "name"): "tool", ("tool", "tcp_offset"): "tcp_offset", ("tool", "payload_kg"): "payload_kg",
    ("tool", "payload_cog_m"): "payload_cog_m",
    ("gripper", "type"): "gripper", ("gripper", "port"): "gripper_port", ("gripper", "timeout_s"): "gripper_timeout_s",
    ("gripper", "activation_timeout_s"): "gripper_activation_timeout_s",
    ("gripper", "move_timeout_s"): "gripper_move_timeout_s",
    ("motion", "speed_factor"): "speed_factor", ("motion", "servo_lookahead_s"): "servo_lookahead_s",
    ("motion", "servo_gain"): "servo_gain",
    ("force", "max_force_n"): "max_force_n", ("force", "max_torque_nm"): "max_torque_nm",
    ("force", "damping"): "force_damping", ("force", "gain_scaling"): "force_gain_scaling",
    ("connection", "watchdog_min_hz"): "watchdog_min_hz", ("connection", "connect_attempts"): "connect_attempts",
    ("connection", "connect_retry_s"): "connect_retry_s",
}


_INT_FIELDS = {"connect_attempts", "gripper_port"}


def load_station(path: str | Path) -> Station:
    """Read and check a station file; raise InputError (one line per problem, with position)."""
    doc = load_yaml(path)
    data = doc.data
    if not isinstance(data, dict):
        raise InputError(doc.problem((), f"a station file must be a mapping, got {type_name(data)}"))
    problems = _schema_problems(doc, STATION_SCHEMA, data)
    if problems:
        raise InputError(problems)
    tool = data["tool"]
    rv = tool["tcp_offset"][3:]
    if math.sqrt(sum(v * v for v in rv)) > math.pi + 1e-9:
        problems.append(doc.problem(("tool", "tcp_offset"), "rotation vector longer than pi: write the equivalent "
                                                            "rotation of at most pi"))
    if math.sqrt(sum(v * v for v in tool["tcp_offset"][:3])) > 0.4:
        problems.append(doc.problem(("tool", "tcp_offset"), "TCP more than 0.4 m from the flange: not a Hand-E tool"))
    if any(abs(c) > 0.3 for c in tool["payload_cog_m"]):
        problems.append(doc.problem(("tool", "payload_cog_m"), "centre of gravity more than 0.3 m from the flange"))
    if problems:
        raise InputError(problems)
    kwargs: dict[str, Any] = {"id": data["id"], "file": str(path), "doc": doc}
    for (section, key), name in _FIELDS.items():
        if key in data.get(section, {}):
            value = data[section][key]
            if isinstance(value, list):
                value = tuple(float(v) for v in value)
            elif isinstance(value, (int, float)) and name not in _INT_FIELDS:
                value = float(value)
            kwargs[name] = value
    return Station(**kwargs)


def resolve_station(station: Station | str | Path | None) -> Station | None:
    if station is None or isinstance(station, Station):
        return station
    return load_station(station)
