"""What the planner hands to the robot: 2 ms samples (exactly the ones that were checked) and their figures."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .timing import SAMPLE_DT


@dataclass
class Trajectory:
    t: np.ndarray  # (N,) s, every 2 ms from 0
    q: np.ndarray  # (N, 6) rad: streamed with servoJ as they are
    qd: np.ndarray  # (N, 6) rad/s
    qdd: np.ndarray  # (N, 6) rad/s^2
    min_clearance_m: float  # minimum robot-cockpit distance over the checked samples
    path_length_rad: float  # joint-space length of the sampled path
    duration_s: float
    planning_time_ms: float
    used_planner: bool  # the straight joint-space segment was blocked: RRT-Connect + shortcutting
    waypoints: np.ndarray = field(default_factory=lambda: np.zeros((0, 6)))  # vertices of the checked path
    closest: tuple[str, str] = ("", "")  # (robot part, cockpit body) at the minimum clearance
    checked_samples: int = 0

    @classmethod
    def stationary(cls, q: np.ndarray, clearance: float, closest: tuple[str, str] = ("", ""),
                   planning_time_ms: float = 0.0) -> "Trajectory":
        q = np.asarray(q, float)[None]
        zero = np.zeros_like(q)
        return cls(np.zeros(1), q.copy(), zero, zero.copy(), clearance, 0.0, 0.0, planning_time_ms, False, q.copy(),
                   closest, 1)

    def __post_init__(self) -> None:
        if len(self.t) > 1 and not np.allclose(np.diff(self.t), SAMPLE_DT, atol=1e-9):
            raise ValueError("trajectory samples must be 2 ms apart")

    def figures(self) -> dict[str, Any]:
        return {
            "path_length_rad": round(self.path_length_rad, 6),
            "duration_s": round(self.duration_s, 4),
            "min_clearance_m": _finite(self.min_clearance_m),
            "planning_time_ms": round(self.planning_time_ms, 3),
            "used_planner": self.used_planner,
        }


@dataclass
class ApproachPlan:
    move: Trajectory  # q_start -> pre-approach pose, joint space
    entry: Trajectory  # pre-approach -> standoff, straight TCP line along the normal
    q_pre: np.ndarray
    q_standoff: np.ndarray
    planning_time_ms: float = 0.0  # the whole approach: IK, path, timing, checks

    def figures(self) -> dict[str, Any]:
        return combine_figures([self.move, self.entry], self.planning_time_ms)


def combine_figures(parts: list[Trajectory], planning_time_ms: float) -> dict[str, Any]:
    return {
        "path_length_rad": round(sum(p.path_length_rad for p in parts), 6),
        "duration_s": round(sum(p.duration_s for p in parts), 4),
        "min_clearance_m": _finite(min((p.min_clearance_m for p in parts), default=float("inf"))),
        "planning_time_ms": round(planning_time_ms, 3),
        "used_planner": any(p.used_planner for p in parts),
    }


def _finite(x: float) -> float | None:
    return round(float(x), 6) if np.isfinite(x) else None
