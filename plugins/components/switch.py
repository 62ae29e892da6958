"""Toggle switch ("LEVER" in the paper's code): a bat handle pushed over centre between 2 or 3 positions."""

from __future__ import annotations

from typing import Any

from arto_exec.components import ROBOT_FAULTS, ActionSpec, ApproachSpec, FaultSpec, PositionedType, force_arg
from arto_exec.plugins import hookimpl


class Switch(PositionedType):
    name = "switch"
    description = "toggle switch: over-centre spring between 2 or 3 positions along its x axis"
    classes = {0: "not moved", 1: "moved by one position and engaged", 2: "moved by two positions and engaged"}
    action_name = "toggle"
    target_key = "to"
    actions = {
        "toggle": ActionSpec(
            "toggle",
            "push the bat handle to the named position",
            {
                "type": "object",
                "additionalProperties": False,
                "required": ["to"],
                "properties": {"to": {"type": ["string", "integer"]}, "force_n": force_arg()},
            },
        )
    }
    faults = {
        **{
            f.name: f
            for f in (
                FaultSpec("stuck", 0, "the switch is jammed in its position"),
                FaultSpec("stiff_spring", 0, "the over-centre force exceeds the commanded force"),
                FaultSpec("insufficient_force", 0, "the commanded force is below the over-centre force"),
            )
        },
        **ROBOT_FAULTS,
    }
    params_schema = {
        "type": "object",
        "additionalProperties": False,
        "required": ["positions", "throw_force_n"],
        "properties": {
            "positions": {"type": "array", "items": {"type": ["string", "integer"]}, "minItems": 2, "maxItems": 3},
            "throw_force_n": {"type": "number", "minimum": 0.5, "maximum": 30, "description": "over-centre force"},
            "throw_angle_deg": {"type": "number", "minimum": 5, "maximum": 60},
            "bat_length_m": {"type": "number", "minimum": 0.005, "maximum": 0.04},
            "command_force_n": {"type": "number", "exclusiveMinimum": 0, "maximum": 50},
            "spring_return_to": {"type": ["string", "integer"], "description": "momentary position, if any"},
        },
    }
    state_schema = {"type": ["string", "integer"]}
    validator: dict[str, Any] = {
        "target_length": 2000,
        "scaling": "standard",
        "channels": ["Fx", "Fy", "Fz", "dX", "dY"],
        "branches": [["Fx", "Fy"], ["Fz"], ["dX", "dY"]],
    }

    def command_force(self, component, args) -> float:
        p = component.params
        return float(args.get("force_n", p.get("command_force_n", 1.6 * p["throw_force_n"])))

    def commanded_load(self, component, action, args):
        return self.command_force(component, args), 0.0

    def check_step(self, component, action, args, state):
        problems = super().check_step(component, action, args, state)
        if not problems and self.command_force(component, args) <= component.params["throw_force_n"]:
            problems.append((("args", "force_n"), "commanded force does not exceed the over-centre force"))
        return problems

    def success_class(self, component, action, args, state) -> int:
        if str(args.get("to")) not in self.positions(component) or str(state) not in self.positions(component):
            return 1
        return abs(self.index_of(component, args["to"]) - self.index_of(component, state))

    def success_map(self):
        return {"toggle": "class 1 when the target is the next position, class 2 when it is two positions away"}

    def approach(self, component, action, args):
        return ApproachSpec(approach_distance=0.05, standoff=0.004)


@hookimpl
def arto_component_types():
    return [Switch()]
