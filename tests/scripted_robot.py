"""A test double of the Robot protocol for sequencer tests: a kinematic arm with scripted faults.

It follows servo targets exactly, holds still in force mode and reports a scripted wrench; it records every call so
tests can assert what was commanded (and that nothing moved after a stop). Physics lives in the real simulator;
this double exists to pin the sequencer's outcome semantics independently of it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from arto_exec.planning.ur5e import UR5e
from arto_exec.robot.protocol import SAFETY_NORMAL, SAFETY_PROTECTIVE_STOP, RobotState

MOTION_CALLS = {"servo_j", "force_mode"}


class _Gripper:
    def __init__(self, robot: "ScriptedRobot") -> None:
        self.robot = robot
        self.pos = 0.0

    def activate(self) -> None:
        self.robot.calls.append(("gripper.activate",))

    def move(self, position: float, speed: float = 1.0, force: float = 0.5) -> None:
        self.robot.calls.append(("gripper.move", position))
        self.pos = position

    def position(self) -> float:
        return self.pos

    def object_detected(self) -> bool:
        return False


@dataclass
class ScriptedRobot:
    q0: np.ndarray
    trip_at_force_cycle: int | None = None  # protective stop after this many force-mode cycles
    interrupt_at_force_cycle: int | None = None  # KeyboardInterrupt (Ctrl-C) after this many force-mode cycles
    wrench: np.ndarray = field(default_factory=lambda: np.zeros(6))
    backend: str = "scripted"

    def __post_init__(self) -> None:
        self.model = UR5e()
        self.q = np.asarray(self.q0, float).copy()
        self.t = 0.0
        self.calls: list[tuple] = []
        self.safety = SAFETY_NORMAL
        self.in_force = False
        self.force_cycles = 0
        self.stopped_at: int | None = None
        self.gripper = _Gripper(self)

    # protocol
    def connect(self) -> None:
        self.calls.append(("connect",))

    def close(self) -> None:
        self.calls.append(("close",))

    def info(self) -> dict[str, Any]:
        return {"serial": "TEST-0001", "controller_version": "5.x (scripted)"}

    def init_period(self) -> float:
        return self.t

    def wait_period(self, t0: Any) -> None:
        self.t += 0.002
        if self.in_force:
            self.force_cycles += 1
            if self.trip_at_force_cycle is not None and self.force_cycles == self.trip_at_force_cycle:
                self.safety = SAFETY_PROTECTIVE_STOP
            if self.interrupt_at_force_cycle is not None and self.force_cycles == self.interrupt_at_force_cycle:
                raise KeyboardInterrupt

    def state(self) -> RobotState:
        return RobotState(t=self.t, q=self.q.copy(), qd=np.zeros(6), tcp_pose=self.model.fk_pose(self.q),
                          tcp_force=self.wrench.copy(), safety_mode=self.safety)

    def servo_j(self, q, lookahead_time=0.1, gain=300.0) -> None:
        self.calls.append(("servo_j",))
        self.q = np.asarray(q, float).copy()

    def servo_stop(self) -> None:
        self.calls.append(("servo_stop",))

    def force_mode_set_damping(self, d) -> None:
        self.calls.append(("force_mode_set_damping", d))

    def force_mode_set_gain_scaling(self, s) -> None:
        self.calls.append(("force_mode_set_gain_scaling", s))

    def force_mode(self, task_frame, selection, wrench, frame_type, limits) -> None:
        self.calls.append(("force_mode",))
        self.in_force = True

    def force_mode_stop(self) -> None:
        self.calls.append(("force_mode_stop",))
        self.in_force = False

    def zero_ft_sensor(self) -> None:
        self.calls.append(("zero_ft_sensor",))

    def set_payload(self, mass, cog) -> None:
        self.calls.append(("set_payload", mass))

    def stop(self) -> None:
        self.calls.append(("stop",))
        self.in_force = False
        if self.stopped_at is None:
            self.stopped_at = len(self.calls)

    def ready(self) -> bool:
        return self.safety == SAFETY_NORMAL

    def motion_after_stop(self) -> list[tuple]:
        if self.stopped_at is None:
            return []
        return [c for c in self.calls[self.stopped_at:] if c[0] in MOTION_CALLS]
