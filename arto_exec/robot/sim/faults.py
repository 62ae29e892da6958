"""Robot-level faults of the simulated UR5e: they make the robot behave as the real one does, never raise.

- ``protective_stop``: the controller stops the arm and reports safety mode 3 (protective stop);
- ``connection_loss``: the RTDE link drops: ``connected`` reads False and the controller halts the arm;
- ``ft_saturation``: the F/T sensor clips at its range on the axis along the action (a constant edge value);
- ``nan_samples``: the F/T stream delivers NaN.

Each fires mid-action: after a drawn number of force-mode cycles (0.2-0.8 s into the program), so the recording
holds a partial action and the supervisor is what stops the step.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ...components import ROBOT_FAULTS
from ..protocol import SAFETY_PROTECTIVE_STOP

TRIGGER_CYCLES = (100, 400)
NAN_BURST = (3, 40)


class RobotFaultSchedule:
    def __init__(self, name: str, rng: np.random.Generator, component: Any = None) -> None:
        if name not in ROBOT_FAULTS:
            raise ValueError(f"unknown robot-level fault {name!r}; known: {sorted(ROBOT_FAULTS)}")
        self.name = name
        self.after = int(rng.integers(*TRIGGER_CYCLES))
        self.nan_burst = int(rng.integers(*NAN_BURST))
        self.component = component
        self.count = 0
        self.fired = False
        self._nan_left = 0

    def tick(self, robot: Any) -> None:
        """Called once per simulated cycle while force mode runs."""
        if self.fired:
            if self._nan_left > 0:
                self._nan_left -= 1
                if self._nan_left == 0:
                    robot.sensor.nan = False
            return
        self.count += 1
        if self.count >= self.after:
            self.fire(robot)

    def fire(self, robot: Any) -> None:
        self.fired = True
        if self.name == "protective_stop":
            robot.safety_mode = SAFETY_PROTECTIVE_STOP
            robot.halt()
        elif self.name == "connection_loss":
            robot.connected = False
            robot.halt()
        elif self.name == "ft_saturation":
            axis = 2
            if self.component is not None:
                axis = int(np.argmax(np.abs(np.asarray(self.component.normal))))
            robot.sensor.saturate_channel = axis
        elif self.name == "nan_samples":
            robot.sensor.nan = True
            self._nan_left = self.nan_burst

    def describe(self) -> dict:
        return {"name": self.name, "after_cycles": self.after, "fired": self.fired}
