"""The ``Robot`` protocol: one interface for the simulator and the real UR5e, shaped like ur_rtde.

Every motion is a 500 Hz loop. Each cycle the program commands (a servo target or a force-mode wrench), then calls
``wait_period`` — the real backend waits for the rest of the 2 ms period, the simulator integrates 2 ms of physics
and returns at once — then reads ``state()``. Commands take effect in the next ``wait_period``.

Conventions: SI units, base frame (the UR controller's, not ROS ``base_link``), poses ``[x, y, z, rx, ry, rz]`` with
a rotation vector, wrenches ``[Fx, Fy, Fz, Tx, Ty, Tz]`` in base-frame orientation as ``getActualTCPForce`` reports.
Faults (protective stop, lost connection) surface as ``arto_exec.errors.RobotFault`` from ``wait_period`` or
``state``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Protocol, Sequence, runtime_checkable

import numpy as np

PERIOD_S = 0.002

# UR safety modes (RTDE ``safety_mode``), the subset the supervisor distinguishes.
SAFETY_NORMAL = 1
SAFETY_REDUCED = 2
SAFETY_PROTECTIVE_STOP = 3
SAFETY_RECOVERY = 4
SAFETY_SAFEGUARD_STOP = 5
SAFETY_SYSTEM_EMERGENCY_STOP = 6
SAFETY_ROBOT_EMERGENCY_STOP = 7
SAFETY_VIOLATION = 8
SAFETY_FAULT = 9
SAFETY_NAMES = {
    1: "normal", 2: "reduced", 3: "protective stop", 4: "recovery", 5: "safeguard stop",
    6: "system emergency stop", 7: "robot emergency stop", 8: "safety violation", 9: "safety fault",
}

FORCE_MODE_FRAME_AS_GIVEN = 2  # ur_rtde forceMode type 2: the task frame is used as given


@dataclass
class RobotState:
    """One 500 Hz sample of the robot, as read after ``wait_period``."""

    t: float  # controller time [s]
    q: np.ndarray  # (6,) joint positions [rad]
    qd: np.ndarray  # (6,) joint velocities [rad/s]
    tcp_pose: np.ndarray  # (6,) base frame
    tcp_force: np.ndarray  # (6,) base-frame orientation, UR sign convention
    safety_mode: int = SAFETY_NORMAL
    program_running: bool = True
    connected: bool = True
    gripper_position: float = 0.0  # 0 open .. 1 closed
    extra: dict[str, Any] = field(default_factory=dict)


@runtime_checkable
class Gripper(Protocol):
    def activate(self) -> None: ...

    def move(self, position: float, speed: float = 1.0, force: float = 0.5) -> None:
        """Go to ``position`` (0 open .. 1 closed) with speed and force as fractions of their maximum."""

    def position(self) -> float: ...

    def object_detected(self) -> bool: ...


@runtime_checkable
class Robot(Protocol):
    backend: str  # "sim" or "ur"
    gripper: Gripper

    def connect(self) -> None: ...

    def close(self) -> None: ...

    def info(self) -> dict[str, Any]:
        """Serial number, controller version and anything else the report should name (may be empty)."""

    # ---- the 500 Hz cycle ----
    def init_period(self) -> Any: ...

    def wait_period(self, t_start: Any) -> None: ...

    def state(self) -> RobotState: ...

    # ---- commands ----
    def servo_j(self, q: Sequence[float], lookahead_time: float = 0.1, gain: float = 300.0) -> None: ...

    def servo_stop(self) -> None: ...

    def force_mode_set_damping(self, damping: float) -> None: ...

    def force_mode_set_gain_scaling(self, scaling: float) -> None: ...

    def force_mode(self, task_frame: Sequence[float], selection: Sequence[int], wrench: Sequence[float],
                   frame_type: int, limits: Sequence[float]) -> None: ...

    def force_mode_stop(self) -> None: ...

    def zero_ft_sensor(self) -> None: ...

    def set_payload(self, mass: float, cog: Sequence[float]) -> None: ...

    # ---- safety ----
    def stop(self) -> None:
        """Stop all motion now (force mode and servo), leave the arm holding its position. Never raises."""

    def ready(self) -> bool:
        """True when the robot can be commanded (connected, normal safety mode, program running)."""
