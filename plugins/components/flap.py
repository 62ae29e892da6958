"""FLAP lever (pedestal): pulled up along +z to lift it out of its gate, moved along x, released into a detent."""

from __future__ import annotations

from typing import Any

from arto_exec.components import ROBOT_FAULTS, ApproachSpec, FaultSpec, PositionedType, position_action
from arto_exec.plugins import hookimpl

from ._lever import GatedLever


class Flap(GatedLever, PositionedType):
    name = "flap"
    description = "FLAP lever: pull-up gate unlock, detents at 0/1/2/3/FULL, locks only when released in a gate"
    classes = {0: "not pulled enough / not unlocked", 1: "not moved far enough laterally (returned or between gates)",
               2: "moved to the commanded position and locked"}
    actions = {"set": position_action("set", "unlock the lever and move it to the named position")}
    faults = {
        **{
            f.name: f
            for f in (
                FaultSpec("gate_stuck", 0, "the gate does not release under the commanded pull"),
                FaultSpec("weak_pull", 0, "the pull-up force is below the gate force"),
                FaultSpec("short_travel", 1, "the lateral motion is cut short before the next gate"),
            )
        },
        **ROBOT_FAULTS,
    }
    params_schema = {
        "type": "object",
        "additionalProperties": False,
        "required": ["positions", "offsets_m", "gate_force_n", "lift_m"],
        "properties": {
            "positions": {"type": "array", "items": {"type": ["string", "integer"]}, "minItems": 2, "maxItems": 6},
            "offsets_m": {"type": "array", "items": {"type": "number"}, "minItems": 2, "maxItems": 6},
            "gate_force_n": {"type": "number", "minimum": 2, "maximum": 80, "description": "pull-up to unlock"},
            "lift_m": {"type": "number", "minimum": 0.003, "maximum": 0.04, "description": "pull-up travel"},
            "detent_force_n": {"type": "number", "minimum": 0, "maximum": 60},
            "friction_n": {"type": "number", "minimum": 0, "maximum": 40},
            "command_force_n": {"type": "number", "exclusiveMinimum": 0, "maximum": 120},
        },
    }
    state_schema = {"type": ["string", "integer"]}
    validator: dict[str, Any] = {
        "target_length": 1800,
        "scaling": "standard",
        "channels": ["Fx", "Fy", "Fz", "dX", "dY", "dZ"],
        "branches": [["Fx", "Fy"], ["Fz"], ["dX", "dY", "dZ"]],
    }

    def check_component(self, component):
        problems = super().check_component(component)
        if component.params["gate_force_n"] >= component.max_force_n:
            problems.append((("params", "gate_force_n"), "gate force is not below max_force_n"))
        return problems

    def commanded_load(self, component, action, args):
        p = component.params
        return float(args.get("force_n", p.get("command_force_n", 1.4 * p["gate_force_n"]))), 0.0

    def success_class(self, component, action, args, state) -> int:
        return 2

    def success_map(self):
        return {"set": "class 2 (moved to the commanded position and locked)"}

    def approach(self, component, action, args):
        return ApproachSpec(approach_distance=0.06, standoff=0.0, grasp=True)

    LATERAL_SPEED = 0.012  # m/s, as in FLAP/0_1__FLAP_1400_n0.csv (the TCP moves 12 mm/s along x)
    UNLOCK_KEY = "gate_force_n"

    @staticmethod
    def lever_label(mech, start: int, target: int) -> int:
        if not mech.unlocked():
            return 0
        return 2 if mech.index_now() == target else 1

    # ---- data generation ----
    sim_nominal_classes = (2,)

    def sim_scenario(self, rng, fault=None, target_class=None) -> dict:
        """A randomised FLAP lever: 3-5 gates 20-30 mm apart, 12-21 N gate force (commands up to 35 N: a stiff
        pull overshoots ~1.4x, and the F/T sensor is rated 50 N), 8-15 mm lift (no public figures: around the demo
        cockpit's estimates)."""
        n = int(rng.integers(3, 6))
        spacing = float(rng.uniform(0.020, 0.030))
        gate = float(rng.uniform(12.0, 21.0))
        params = {"positions": [str(i) for i in range(n - 1)] + ["FULL"],
                  "offsets_m": [spacing * i for i in range(n)], "gate_force_n": gate,
                  "lift_m": float(rng.uniform(0.008, 0.015)), "detent_force_n": gate * float(rng.uniform(0.2, 0.5)),
                  "friction_n": gate * float(rng.uniform(0.08, 0.2)),
                  "command_force_n": gate * float(rng.uniform(1.5, 1.65))}
        k0 = int(rng.integers(n))
        k1 = k0 + 1 if (k0 + 1 < n and (k0 == 0 or rng.random() < 0.5)) else k0 - 1
        return {"params": params, "state": params["positions"][k0], "action": "set",
                "args": {"position": params["positions"][k1]}, "max_force_n": 50.0}


@hookimpl
def arto_component_types():
    return [Flap()]
