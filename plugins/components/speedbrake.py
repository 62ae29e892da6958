"""Speed-brake lever (pedestal): pulled up to unlock (arm), moved along x through RET / 1/2 / FULL."""

from __future__ import annotations

from typing import Any

from arto_exec.components import ROBOT_FAULTS, ActionSpec, ApproachSpec, FaultSpec, PositionedType, force_arg
from arto_exec.plugins import hookimpl


class SpeedBrake(PositionedType):
    name = "speedbrake"
    description = "speed-brake lever: pull to unlock/arm, RET / 1/2 / FULL, a middle state that can be skipped"
    classes = {0: "not unlocked / wrong direction / not clamped", 1: "not moved far enough",
               2: "moved too far (skipped the middle state)", 3: "moved to the commanded position"}
    actions = {
        "set": ActionSpec(
            "set",
            "unlock the lever and move it to the named position",
            {
                "type": "object",
                "additionalProperties": False,
                "required": ["position"],
                "properties": {"position": {"type": ["string", "integer"]}, "force_n": force_arg()},
            },
        )
    }
    faults = {
        **{
            f.name: f
            for f in (
                FaultSpec("not_unlocked", 0, "the pull-up is too weak to unlock the lever"),
                FaultSpec("short_travel", 1, "the lateral motion stops before the target detent"),
                FaultSpec("overshoot", 2, "the lever is pushed past the middle state"),
            )
        },
        **ROBOT_FAULTS,
    }
    params_schema = {
        "type": "object",
        "additionalProperties": False,
        "required": ["positions", "offsets_m", "unlock_force_n", "lift_m"],
        "properties": {
            "positions": {"type": "array", "items": {"type": "string"}, "minItems": 3, "maxItems": 3},
            "offsets_m": {"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3},
            "unlock_force_n": {"type": "number", "minimum": 2, "maximum": 60},
            "lift_m": {"type": "number", "minimum": 0.002, "maximum": 0.03},
            "detent_force_n": {"type": "number", "minimum": 0, "maximum": 40},
            "friction_n": {"type": "number", "minimum": 0, "maximum": 30},
            "command_force_n": {"type": "number", "exclusiveMinimum": 0, "maximum": 100},
        },
    }
    state_schema = {"type": "string"}
    validator: dict[str, Any] = {
        "target_length": 1800,
        "scaling": "standard",
        "channels": ["Fx", "Fy", "Fz", "dX", "dY", "dZ"],
        "branches": [["Fx", "Fy"], ["Fz"], ["dX", "dY", "dZ"]],
    }

    def commanded_load(self, component, action, args):
        p = component.params
        return float(args.get("force_n", p.get("command_force_n", 1.4 * p["unlock_force_n"]))), 0.0

    def success_class(self, component, action, args, state) -> int:
        return 3

    def success_map(self):
        return {"set": "class 3 (moved to the commanded position)"}

    def approach(self, component, action, args):
        return ApproachSpec(approach_distance=0.06, standoff=0.0, grasp=True)


@hookimpl
def arto_component_types():
    return [SpeedBrake()]
