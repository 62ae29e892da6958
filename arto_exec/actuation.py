"""What an actuation program gets: the robot behind a supervised, recorded 500 Hz cycle.

The component type's ``actuate(ctx)`` commands the robot each cycle and calls ``ctx.cycle()``, which advances one
period, reads the state, runs the safety supervisor and stores the sample. The same program runs on every backend.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .components import ApproachSpec, ComponentType
from .errors import RobotFault
from .procedure.model import Component
from .recording import Recorder
from .robot.protocol import FORCE_MODE_FRAME_AS_GIVEN, Robot, RobotState
from .robot.supervisor import Supervisor
from .transforms import pose_from_frame

MAX_ACTION_S = 20.0  # an actuation that has not ended by then is a fault, not a slow success


@dataclass
class ActuationContext:
    robot: Robot
    component: Component
    ctype: ComponentType
    action: str
    args: dict[str, Any]
    state: Any  # the component's state before the action
    approach: ApproachSpec
    supervisor: Supervisor
    recorder: Recorder = field(default_factory=Recorder)
    max_cycles: int = int(MAX_ACTION_S / 0.002)
    last: RobotState | None = None
    notes: dict[str, Any] = field(default_factory=dict)  # program facts for the metadata (e.g. peak force)

    @property
    def task_frame(self) -> np.ndarray:
        """The component frame at its current contact point, as a UR pose (for ``force_mode``)."""
        return pose_from_frame(self.component.contact_point(self.state), self.component.rotation)

    def cycle(self) -> RobotState:
        if len(self.recorder) >= self.max_cycles:
            raise RobotFault(f"actuation of {self.component.id} did not finish within {MAX_ACTION_S:g} s",
                             code="timeout")
        t0 = self.robot.init_period()
        self.robot.wait_period(t0)
        s = self.robot.state()
        self.recorder.add(s.t, s.tcp_pose, s.tcp_force, s.q)
        self.last = s
        self.supervisor.check(s)
        return s

    def force_mode(self, selection, wrench_local, limits, damping: float = 0.005, gain_scaling: float = 1.0) -> None:
        """Force mode in the component frame (type 2: frame as given)."""
        self.robot.force_mode(self.task_frame, list(selection), list(wrench_local), FORCE_MODE_FRAME_AS_GIVEN,
                              list(limits))

    def hold(self, cycles: int) -> RobotState:
        s = self.last
        for _ in range(cycles):
            s = self.cycle()
        return s
