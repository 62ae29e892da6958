"""Collision-free motion for the cobot: UR5e model, collision world, IK, RRT-Connect, Ruckig timing at 500 Hz."""

from .planner import Planner
from .trajectory import ApproachPlan, Trajectory

__all__ = ["Planner", "Trajectory", "ApproachPlan"]
