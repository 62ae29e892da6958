"""What a component-type plugin provides, and the shared base classes the built-in types use.

A component type brings everything about its kind of control: the actions it accepts and their arguments, the
checks that can be made before the robot moves, the state each action leaves it in, its class taxonomy (which class
means success for which commanded action), its fault catalog, the force-mode program that actuates it, its
mechanism for the simulator and its validator configuration. The core knows none of them by name.

A plugin returns instances of ``ComponentType`` (or anything with the same attributes) from the
``arto_component_types`` hook.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # pragma: no cover
    from .procedure.model import Component

Problem = tuple[tuple, str]  # (path relative to the step's args or the component, message)


@dataclass(frozen=True)
class ActionSpec:
    name: str
    description: str
    args_schema: dict[str, Any]  # JSON Schema of the step's ``args`` object


@dataclass(frozen=True)
class FaultSpec:
    """A physical condition the simulator can impose, and the class it is expected to produce."""

    name: str
    expected_class: int
    description: str
    robot_level: bool = False  # robot faults (protective stop, ...) end the step in ERROR, not a class


@dataclass
class ApproachSpec:
    """How the tool meets the component: offsets along the component's +z (normal), metres."""

    approach_distance: float = 0.06  # joint-space path ends here, straight Cartesian line from here
    standoff: float = 0.005  # the actuation program starts this far out of contact
    tool_yaw: float = 0.0  # rotation of the tool about the normal [rad], relative to the component x axis
    grasp: bool = False  # close the gripper on the control (knobs, levers) instead of pushing with the finger


# Robot-level faults every type accepts: they are conditions of the robot, not of the mechanism.
ROBOT_FAULTS: dict[str, FaultSpec] = {
    f.name: f
    for f in (
        FaultSpec("protective_stop", -1, "the controller raises a protective stop mid-action", True),
        FaultSpec("connection_loss", -1, "the RTDE connection drops mid-action", True),
        FaultSpec("ft_saturation", -1, "the F/T sensor saturates at its range mid-action", True),
        FaultSpec("nan_samples", -1, "the F/T stream delivers NaN samples", True),
    )
}


class ComponentType:
    """Base class for component-type plugins. Subclasses set the class attributes and override the hooks."""

    name: str = ""
    description: str = ""
    classes: dict[int, str] = {}
    faults: dict[str, FaultSpec] = {}
    actions: dict[str, ActionSpec] = {}
    # JSON Schema of the type's ``params`` block in the cockpit file and of its ``state`` value.
    params_schema: dict[str, Any] = {"type": "object"}
    state_schema: dict[str, Any] = {}
    # Validator configuration (channels, branches, target length, preprocessing, architecture).
    validator: dict[str, Any] = {}
    version: str = "1"

    # ---- checks before anything moves -------------------------------------------------------------------------
    def check_component(self, component: "Component") -> list[Problem]:
        """Consistency of a component's params and state beyond what the JSON Schema can say."""
        return []

    def check_step(self, component: "Component", action: str, args: dict, state: Any) -> list[Problem]:
        """Problems with commanding ``action(args)`` on ``component`` when it is in ``state``.

        Paths are relative to the step (e.g. ``("args", "detents")``).
        """
        return []

    def commanded_load(self, component: "Component", action: str, args: dict) -> tuple[float, float]:
        """The (force [N], torque [N m]) the program will command, for the limit checks."""
        return 0.0, 0.0

    def success_class(self, component: "Component", action: str, args: dict, state: Any) -> int:
        """The class that means the commanded action had its intended effect."""
        raise NotImplementedError

    def next_state(self, component: "Component", action: str, args: dict, state: Any) -> Any:
        """The state the component is in after a successful action."""
        return state

    # Classes after which the control is known to be where it started (e.g. "not pressed", "not unlocked"), and
    # classes in which the commanded target was reached although the action failed (e.g. "released abruptly").
    unchanged_classes: frozenset[int] = frozenset({0})
    reached_classes: frozenset[int] = frozenset()

    def state_after(self, component: "Component", action: str, args: dict, state: Any, class_index: int) -> Any:
        """The state the component is believed to be in after an action classified as ``class_index``.

        ``None`` means unknown (a lever left between gates, a knob overturned between detents): the sequencer then
        skips later steps on the component rather than plan an approach to a control that may not be there.
        """
        if class_index == self.success_class(component, action, args, state) or class_index in self.reached_classes:
            return self.next_state(component, action, args, state)
        if class_index in self.unchanged_classes:
            return state
        return None

    def cause(self, class_index: int, component: "Component", action: str, args: dict) -> str:
        """The failure cause in words, for the report."""
        return self.classes.get(class_index, f"class {class_index}")

    def approach(self, component: "Component", action: str, args: dict) -> ApproachSpec:
        return ApproachSpec()

    def describe(self) -> dict[str, Any]:
        """JSON-friendly description for ``arto-exec plugins``."""
        return {
            "name": self.name,
            "description": self.description,
            "version": self.version,
            "actions": {
                a.name: {"description": a.description, "args": a.args_schema} for a in self.actions.values()
            },
            "classes": {str(k): v for k, v in sorted(self.classes.items())},
            "success": self.success_map(),
            "faults": {f.name: f.expected_class for f in self.faults.values()},
            "fault_descriptions": {f.name: f.description for f in self.faults.values()},
        }

    def success_map(self) -> dict[str, str]:
        """Which class means success for which action (in words)."""
        return {}

    # ---- execution (the sim and ur backends run the same program) ---------------------------------------------
    def actuate(self, ctx: Any) -> None:
        """The 500 Hz force-mode program for one action; ``ctx`` is an ``arto_exec.actuation.ActuationContext``."""
        raise NotImplementedError(f"component type {self.name!r} has no actuation program")

    def mechanism(self, component: "Component", rng: Any, fault: str | None) -> Any:
        """The simulated mechanism of ``component`` (see ``arto_exec.robot.sim``), with an optional fault."""
        raise NotImplementedError(f"component type {self.name!r} has no simulated mechanism")


def force_arg(description: str = "commanded force [N]; default from the component") -> dict[str, Any]:
    return {"type": "number", "exclusiveMinimum": 0, "description": description}


def position_action(name: str, description: str, key: str = "position") -> ActionSpec:
    """The action of a control with named positions: move it to ``args[key]`` (optionally with a force)."""
    return ActionSpec(name, description, {
        "type": "object",
        "additionalProperties": False,
        "required": [key],
        "properties": {key: {"type": ["string", "integer"]}, "force_n": force_arg()},
    })


class PositionedType(ComponentType):
    """Controls with named positions (toggle switches and the FLAP, LDG and speed-brake levers)."""

    action_name = "set"
    target_key = "position"

    def positions(self, component: "Component") -> list[str]:
        return [str(p) for p in component.params["positions"]]

    def check_component(self, component: "Component") -> list[Problem]:
        problems: list[Problem] = []
        positions = self.positions(component)
        if len(set(positions)) != len(positions):
            problems.append((("params", "positions"), "position names must be unique"))
        if str(component.state) not in positions:
            problems.append((("state",), f"'{component.state}' is not one of the positions {positions}"))
        offsets = component.params.get("offsets_m")
        if offsets is not None and len(offsets) != len(positions):
            problems.append((("params", "offsets_m"), f"needs {len(positions)} values, one per position"))
        return problems

    def check_step(self, component: "Component", action: str, args: dict, state: Any) -> list[Problem]:
        positions = self.positions(component)
        target = str(args.get(self.target_key))
        if target not in positions:
            return [(("args", self.target_key), f"'{target}' is not a position of {component.id}: {positions}")]
        if target == str(state):
            return [(("args", self.target_key), f"{component.id} is already at {target}")]
        return []

    def commanded_load(self, component: "Component", action: str, args: dict) -> tuple[float, float]:
        return float(args.get("force_n", component.params.get("command_force_n", 0.0))), 0.0

    def next_state(self, component: "Component", action: str, args: dict, state: Any) -> Any:
        return str(args[self.target_key])

    def index_of(self, component: "Component", position: Any) -> int:
        return self.positions(component).index(str(position))
