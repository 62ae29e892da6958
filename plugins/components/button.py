"""Push-button (AUTOBRAKE LO/MED/MAX, ATC keys, ...): pressed along -z of its frame with the finger tool."""

from __future__ import annotations

from typing import Any

from arto_exec.components import ROBOT_FAULTS, ActionSpec, ApproachSpec, ComponentType, FaultSpec, force_arg
from arto_exec.plugins import hookimpl


class Button(ComponentType):
    name = "button"
    description = "push-button: free travel, spring, tactile snap at the actuation point, hard bottom"
    classes = {0: "not pressed (pressed the frame, or not far enough)", 1: "pressed"}
    actions = {
        "press": ActionSpec(
            "press",
            "press the button once and release it",
            {
                "type": "object",
                "additionalProperties": False,
                "properties": {
                    "force_n": force_arg(),
                    "hold_s": {"type": "number", "minimum": 0, "maximum": 5, "description": "time held at the bottom"},
                },
            },
        )
    }
    faults = {
        **{
            f.name: f
            for f in (
                FaultSpec("stuck", 0, "the button is jammed: it does not travel under the commanded force"),
                FaultSpec("stiff_spring", 0, "the spring is so stiff that the commanded force never reaches the snap"),
                FaultSpec("misaligned_bezel", 0, "the approach is off-centre and the finger lands on the bezel"),
                FaultSpec("insufficient_force", 0, "the commanded force is below the actuation force"),
            )
        },
        **ROBOT_FAULTS,
    }
    params_schema = {
        "type": "object",
        "additionalProperties": False,
        "required": ["travel_m", "actuation_force_n"],
        "properties": {
            "travel_m": {"type": "number", "minimum": 0.0005, "maximum": 0.01, "description": "stroke to the bottom"},
            "snap_at_m": {"type": "number", "minimum": 0.0002, "maximum": 0.01, "description": "actuation point"},
            "actuation_force_n": {"type": "number", "minimum": 0.5, "maximum": 30},
            "snap_drop": {"type": "number", "minimum": 0, "maximum": 0.9, "description": "force drop fraction"},
            "command_force_n": {"type": "number", "exclusiveMinimum": 0, "maximum": 50},
            "latching": {"type": "boolean"},
            "cap_size_m": {"type": "number", "minimum": 0.005, "maximum": 0.05, "description": "cap side length"},
        },
    }
    state_schema = {"enum": ["off", "on"], "default": "off"}
    validator: dict[str, Any] = {
        "target_length": 800,
        "transient_isolation": True,
        "scaling": None,
        "channels": ["Fz", "Tx", "Ty", "dZ"],
        "branches": [["Fz"], ["Tx", "Ty"], ["dZ"]],
    }

    def check_component(self, component):
        p = component.params
        problems = []
        if p.get("snap_at_m", 0) > p["travel_m"]:
            problems.append((("params", "snap_at_m"), "actuation point lies beyond the travel"))
        if component.params["actuation_force_n"] >= component.max_force_n:
            problems.append((("params", "actuation_force_n"), "actuation force is not below max_force_n"))
        return problems

    def command_force(self, component, args) -> float:
        p = component.params
        return float(args.get("force_n", p.get("command_force_n", 1.6 * p["actuation_force_n"])))

    def commanded_load(self, component, action, args):
        return self.command_force(component, args), 0.0

    def check_step(self, component, action, args, state):
        force = self.command_force(component, args)
        if force <= component.params["actuation_force_n"]:
            return [(("args", "force_n"), f"commanded force {force:g} N does not exceed the actuation force "
                     f"{component.params['actuation_force_n']:g} N of {component.id}: it cannot press it")]
        return []

    def success_class(self, component, action, args, state) -> int:
        return 1

    def next_state(self, component, action, args, state):
        if component.params.get("latching", False):
            return "off" if state == "on" else "on"
        return state

    def success_map(self):
        return {"press": "class 1 (pressed)"}

    def approach(self, component, action, args):
        return ApproachSpec(approach_distance=0.05, standoff=0.004)


@hookimpl
def arto_component_types():
    return [Button()]
