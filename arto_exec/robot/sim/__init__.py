"""The embedded simulator: a UR5e + Hand-E (``SimRobot``) in a cockpit of simulated mechanisms.

``make_sim`` is the ``sim`` backend factory; ``arto_exec.robot.sim.mechanism`` is what component-type plugins build
their mechanisms from; ``arto_exec.robot.sim.datagen`` generates labelled training recordings.
"""

from .robot import SimGripper, SimRobot, make_sim

__all__ = ["SimGripper", "SimRobot", "make_sim"]
