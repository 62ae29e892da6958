"""Example component-type plugin: a push-button recessed in a guard ring (e.g. ENG MASTER-style guarded controls).

It shows every part a component type brings, in one module:
- the action and its argument schema (``press``), the checks made before anything moves, the state it leaves;
- the class taxonomy (which class means success) and the fault catalog (fault -> the class it should cause);
- the force-mode actuation program (here the built-in button's program, reused: the press is the same motion);
- the simulated mechanism: the built-in plunger model behind a guard ring that stands above the cap, so a finger
  that is off-centre by more than the bore clearance lands on the ring and never reaches the cap;
- the scenario generator for ``arto-exec simulate`` (domain randomisation ranges) and the validator configuration.
"""

from __future__ import annotations

from typing import Any

from arto_components.button import Button, ButtonMechanism

from arto_exec.components import ROBOT_FAULTS, ActionSpec, ApproachSpec, FaultSpec, force_arg
from arto_exec.plugins import hookimpl
from arto_exec.robot.sim.mechanism import Tool


class GuardedButton(Button):
    name = "guarded_button"
    description = "push-button recessed in a guard ring: the finger must enter the ring's bore to reach the cap"
    version = "0.1.0"
    classes = {0: "not pressed (finger on the guard ring, or the button did not travel)", 1: "pressed"}
    actions = {
        "press": ActionSpec("press", "reach through the guard ring and press the button once",
                            {"type": "object", "additionalProperties": False,
                             "properties": {"force_n": force_arg(), "hold_s": {"type": "number", "minimum": 0,
                                                                               "maximum": 5}}}),
    }
    faults = {
        **{f.name: f for f in (
            FaultSpec("stuck", 0, "the plunger is jammed in its guide"),
            FaultSpec("off_bore", 0, "the approach is off-centre by more than the bore clearance: the finger "
                                     "lands on the guard ring"),
            FaultSpec("insufficient_force", 0, "the commanded force is below the actuation force"),
        )},
        **ROBOT_FAULTS,
    }
    params_schema = {
        "type": "object",
        "additionalProperties": False,
        "required": ["travel_m", "actuation_force_n", "bore_diameter_m", "recess_m"],
        "properties": {
            **Button.params_schema["properties"],
            "bore_diameter_m": {"type": "number", "minimum": 0.011, "maximum": 0.04,
                                "description": "inner diameter of the guard ring (the finger is 10 mm)"},
            "recess_m": {"type": "number", "minimum": 0.0, "maximum": 0.015,
                         "description": "how far the cap sits below the top of the ring"},
        },
    }
    # The validator: which recorded channels the 1D CNN reads, grouped into branches, and how they are prepared.
    validator: dict[str, Any] = {
        "success_classes": [1],
        "architecture": "1d",
        "target_length": 800,
        "transient_isolation": True,  # the paper's energy-based isolation of the press transient
        "scaling": None,  # forces keep their absolute scale (as for the built-in button)
        "channels": ["Fz", "Tx", "Ty", "dZ"],
        "branches": [["Fz"], ["Tx", "Ty"], ["dZ"]],
        "conv": [[16, 40, 4], [32, 20, 4]],
        "dense": [64, 16],
        "dropout": 0.3,
        "gains": {"dZ": 1000.0},  # travel in mm
    }

    def check_component(self, component):
        problems = super().check_component(component)
        if component.params["bore_diameter_m"] < 0.0105:
            problems.append((("params", "bore_diameter_m"), "the 10 mm finger does not fit the bore"))
        return problems

    def approach(self, component, action, args):
        # Start the force-mode press above the ring, on the bore axis.
        return ApproachSpec(approach_distance=0.05, standoff=0.004 + float(component.params["recess_m"]))

    def mechanism(self, component, rng, fault):
        return GuardedButtonMechanism(self, component, rng, fault)

    sim_nominal_classes = (1,)

    def sim_scenario(self, rng, fault=None, target_class=None) -> dict:
        """The built-in button's randomisation plus a guard ring: bore 12-20 mm, recess 2-8 mm."""
        sc = super().sim_scenario(rng, fault=fault, target_class=target_class)
        sc["params"]["bore_diameter_m"] = float(rng.uniform(0.012, 0.020))
        sc["params"]["recess_m"] = float(rng.uniform(0.002, 0.008))
        sc["params"]["cap_size_m"] = min(sc["params"].get("cap_size_m", 0.015), sc["params"]["bore_diameter_m"] - 0.001)
        return sc


class GuardedButtonMechanism(ButtonMechanism):
    """The built-in plunger, with the bezel replaced by a guard ring whose top stands ``recess_m`` above the cap."""

    def __init__(self, ct, component, rng, fault=None) -> None:
        self.bore_r = 0.5 * float(component.params["bore_diameter_m"])
        self.recess = float(component.params["recess_m"])
        super().__init__(ct, component, rng, None)
        # the ring is at the cap's height plus the recess: a finger outside the bore meets it first
        self.protrusion = self.protrusion - self.recess
        if fault is not None:
            self.set_fault(fault, rng)

    def step(self, tool: Tool):
        u, v, w = self.local(tool.p)
        r = tool.geometry.finger_radius_m
        off = ((u - self.offset_u) ** 2 + (v - self.offset_v) ** 2) ** 0.5
        if off + r > self.bore_r:
            # the finger rests on the ring: it cannot reach the cap, whatever the cap would do
            pen = -w - self.protrusion
            self.in_contact = pen > 0.0
            return self.wrench(0.0, 0.0, self.k_bz * pen, 0.0, 0.0, 0.0) if pen > 0.0 else None
        return super().step(tool)

    def set_fault(self, name, rng, context=None) -> None:
        if name == "off_bore":
            dist = self.bore_r + float(rng.uniform(0.5e-3, 3e-3))  # finger centre beyond the bore edge - r
            self.offset_u = dist if rng.random() < 0.5 else -dist
            self.fault = name
            return
        super().set_fault(name, rng, context)


@hookimpl
def arto_component_types():
    return [GuardedButton()]
