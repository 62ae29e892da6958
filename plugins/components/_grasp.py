"""What a grasping program does when the Hand-E closes on nothing (its object detection says no part)."""

from __future__ import annotations

from ._program import Program

HOLD_S = 0.2  # recorded after the grasp failed: the evidence the report shows
OPEN_FORCE = 0.5


def abort_ungrasped(prog: Program, part: str) -> None:
    """Record a short hold, let go and say why, so that the step is never a PASS whatever the validator makes of a
    recording in which nothing was actuated (the sequencer turns the notes into INCONCLUSIVE, or FAIL when the
    validator sees a failure too)."""
    prog.hold(int(HOLD_S / 0.002))
    prog.robot.force_mode_stop()
    prog.robot.gripper.move(0.0, 1.0, OPEN_FORCE)
    prog.finish()
    why = f"the gripper closed without detecting the {part}; nothing was actuated"
    prog.note(grasped=False, failure=why, untested=why)
