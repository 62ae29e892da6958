"""Rotary knob with detents (FCU ALT/HDG/SPD, ECAM, radio selectors): grasped and turned about its +z axis."""

from __future__ import annotations

from typing import Any

from arto_exec.components import ROBOT_FAULTS, ActionSpec, ApproachSpec, ComponentType, FaultSpec
from arto_exec.plugins import hookimpl

MAX_DETENTS_PER_ACTION = 3  # the taxonomy distinguishes turns of 1, 2 and 3 states


class Knob(ComponentType):
    name = "knob"
    description = "rotary knob: detent torque profile, friction, optional end stops"
    classes = {
        0: "not turned enough to reach the next state",
        1: "turned by 1 state and engaged",
        2: "turned by 2 states and engaged",
        3: "turned by 3 states and engaged",
        4: "overturned between states 1 and 2 (not engaged)",
        5: "overturned between states 2 and 3 (not engaged)",
    }
    actions = {
        "rotate": ActionSpec(
            "rotate",
            "turn the knob by a number of detents (positive = counter-clockwise about +z)",
            {
                "type": "object",
                "additionalProperties": False,
                "required": ["detents"],
                "properties": {
                    "detents": {"type": "integer", "minimum": -MAX_DETENTS_PER_ACTION,
                                "maximum": MAX_DETENTS_PER_ACTION, "not": {"const": 0}},
                    "torque_nm": {"type": "number", "exclusiveMinimum": 0},
                },
            },
        )
    }
    faults = {
        **{
            f.name: f
            for f in (
                FaultSpec("stiff_detent", 0, "the detent torque exceeds the commanded torque (under-rotation)"),
                FaultSpec("overturn_1_2", 4, "the rotation overshoots and stops between states 1 and 2"),
                FaultSpec("overturn_2_3", 5, "the rotation overshoots and stops between states 2 and 3"),
                FaultSpec("slipping_grasp", 0, "the gripper pads slip on the knob cap"),
            )
        },
        **ROBOT_FAULTS,
    }
    params_schema = {
        "type": "object",
        "additionalProperties": False,
        "required": ["detents", "detent_torque_nm"],
        "properties": {
            "detents": {"type": "integer", "minimum": 2, "maximum": 72, "description": "number of positions"},
            "detent_angle_deg": {"type": "number", "minimum": 3, "maximum": 90},
            "detent_torque_nm": {"type": "number", "minimum": 0.02, "maximum": 2.0},
            "friction_nm": {"type": "number", "minimum": 0, "maximum": 1.0},
            "end_stops": {"type": "boolean", "description": "false for endless encoders (FCU ALT)"},
            "command_torque_nm": {"type": "number", "exclusiveMinimum": 0, "maximum": 5},
            "diameter_m": {"type": "number", "minimum": 0.008, "maximum": 0.06},
        },
    }
    state_schema = {"type": "integer", "minimum": 0, "default": 0}
    validator: dict[str, Any] = {
        "target_length": 2000,
        "scaling": "standard",
        "channels": ["Tz", "Fx", "Fy", "Fz"],
        "branches": [["Tz"], ["Fx", "Fy"], ["Fz"]],
    }

    def command_torque(self, component, args) -> float:
        p = component.params
        return float(args.get("torque_nm", p.get("command_torque_nm", 1.8 * p["detent_torque_nm"])))

    def commanded_load(self, component, action, args):
        return 0.0, self.command_torque(component, args)

    def check_component(self, component):
        p = component.params
        if p.get("end_stops", True) and not 0 <= int(component.state) < p["detents"]:
            return [(("state",), f"position {component.state} outside 0..{p['detents'] - 1}")]
        return []

    def check_step(self, component, action, args, state):
        p = component.params
        n = int(args["detents"])
        problems = []
        if p.get("end_stops", True):
            target = int(state) + n
            if not 0 <= target < p["detents"]:
                problems.append((("args", "detents"), f"turning {n:+d} from position {state} leaves the "
                                 f"{p['detents']} positions of {component.id} (0..{p['detents'] - 1})"))
        if self.command_torque(component, args) <= p["detent_torque_nm"]:
            problems.append((("args", "torque_nm"), "commanded torque does not exceed the detent torque"))
        return problems

    def success_class(self, component, action, args, state) -> int:
        return abs(int(args["detents"]))

    def next_state(self, component, action, args, state):
        target = int(state) + int(args["detents"])
        return target if component.params.get("end_stops", True) else target % component.params["detents"]

    def success_map(self):
        return {"rotate": "class |detents| (1, 2 or 3): turned by that many states and engaged"}

    def approach(self, component, action, args):
        return ApproachSpec(approach_distance=0.05, standoff=0.0, grasp=True)


@hookimpl
def arto_component_types():
    return [Knob()]
