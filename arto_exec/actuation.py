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
    _t0: Any = None
    _frame: Any = None

    @property
    def task_frame(self) -> np.ndarray:
        """The component frame at its contact point in the state before the action, as a UR pose (for
        ``force_mode``); computed once per action (the conversion is too slow for every cycle)."""
        if self._frame is None:
            self._frame = pose_from_frame(self.component.contact_point(self.state), self.component.rotation)
        return self._frame

    def cycle(self) -> RobotState:
        """End this 2 ms period (the command of this cycle is already sent), read, record, supervise."""
        recorder, robot = self.recorder, self.robot
        if len(recorder) >= self.max_cycles:
            raise RobotFault(f"actuation of {self.component.id} did not finish within {MAX_ACTION_S:g} s",
                             code="timeout")
        # The next period starts as soon as this one is read, so the program's own computing time lies inside
        # the period instead of stretching it (ur_rtde initPeriod/waitPeriod semantics).
        t0 = self._t0
        robot.wait_period(robot.init_period() if t0 is None else t0)
        s = robot.state()
        recorder.add(s.t, s.tcp_pose, s.tcp_force, s.q)  # first: a faulty sample is evidence too
        self.last = s
        self._t0 = robot.init_period()
        self.supervisor.check(s)
        return s

    def force_mode(self, selection, wrench_local, limits) -> None:
        """Force mode in the component frame (type 2: frame as given). Damping and gain scaling are the program's
        to set (``robot.force_mode_set_damping`` / ``force_mode_set_gain_scaling``) before the first call."""
        self.robot.force_mode(self.task_frame, list(selection), list(wrench_local), FORCE_MODE_FRAME_AS_GIVEN,
                              list(limits))

    def hold(self, cycles: int) -> RobotState:
        s = self.last
        for _ in range(cycles):
            s = self.cycle()
        return s
