"""Streaming a planned trajectory to the robot, one servo target per 2 ms cycle, under the safety supervisor."""

from __future__ import annotations

from typing import Any

import numpy as np

from .robot.protocol import Robot
from .robot.supervisor import Supervisor

SERVO_LOOKAHEAD_S = 0.1  # ur_rtde range 0.03-0.2: smoother tracking at a little lag
SERVO_GAIN = 300.0  # ur_rtde range 100-2000
SETTLE_CYCLES = 50  # hold the last target for 100 ms so the arm is at rest before zeroing or contact


def stream_trajectory(robot: Robot, q_samples: np.ndarray, supervisor: Supervisor, *,
                      lookahead: float | None = None, gain: float | None = None,
                      settle_cycles: int = SETTLE_CYCLES) -> dict[str, Any]:
    """Send every sample of ``q_samples`` (N, 6) with ``servo_j``; return tracking-error statistics.

    Lookahead and gain default to the robot's station settings where it has them. The caller stops the robot on
    any exception (RobotFault from the backend or the supervisor).
    """
    lookahead = getattr(robot, "servo_lookahead_s", SERVO_LOOKAHEAD_S) if lookahead is None else lookahead
    gain = getattr(robot, "servo_gain", SERVO_GAIN) if gain is None else gain
    q_samples = np.asarray(q_samples, dtype=float)
    n = len(q_samples)
    err_max = 0.0
    err_sum = 0.0
    total = n + settle_cycles
    t0 = robot.init_period()
    for k in range(total):
        target = q_samples[min(k, n - 1)]
        robot.servo_j(target, lookahead, gain)
        robot.wait_period(t0)
        s = robot.state()
        t0 = robot.init_period()  # the next period starts now: checking below stays inside the 2 ms budget
        supervisor.check(s)
        if k < n:
            e = float(np.max(np.abs(s.q - target)))
            err_max = max(err_max, e)
            err_sum += e
    robot.servo_stop()
    final_err = float(np.max(np.abs(robot.state().q - q_samples[-1]))) if n else 0.0
    return {
        "samples": n,
        "tracking_error_max_rad": err_max,
        "tracking_error_mean_rad": err_sum / max(n, 1),
        "final_error_rad": final_err,
        "robot_time_s": total * 0.002,
    }
