"""Speed-brake lever (pedestal): pulled up to unlock (arm), moved along x through RET / 1/2 / FULL."""

from __future__ import annotations

from typing import Any

from arto_exec.components import ROBOT_FAULTS, ApproachSpec, FaultSpec, PositionedType, position_action
from arto_exec.plugins import hookimpl

from ._lever import GatedLever


class SpeedBrake(GatedLever, PositionedType):
    name = "speedbrake"
    description = "speed-brake lever: pull to unlock/arm, RET / 1/2 / FULL, a middle state that can be skipped"
    classes = {0: "not unlocked / wrong direction / not clamped", 1: "not moved far enough",
               2: "moved too far (skipped the middle state)", 3: "moved to the commanded position"}
    actions = {"set": position_action("set", "unlock the lever and move it to the named position")}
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

    LATERAL_SPEED = 0.02  # m/s (SPEED/12_F__FLAP_1500_n0.csv moves 13 mm/s; a little faster keeps ~1500-1800 samples)
    DETENT_SHARE = 0.4

    @staticmethod
    def lever_label(mech, start: int, target: int) -> int:
        if not mech.unlocked():
            return 0
        d = 1 if target > start else -1
        k = mech.index_now()
        if k is None:  # left between detents: where is it against the target?
            s = (mech.s - mech.gates[target]) * (1 if mech.gates[target] > mech.gates[start] else -1)
            return 2 if s > 0 else 1
        if k == target:
            return 3
        if (k - start) * d < 0:
            return 0  # moved the wrong way
        return 2 if (k - target) * d > 0 else 1

    # ---- data generation ----
    sim_nominal_classes = (3,)

    def sim_scenario(self, rng, fault=None, target_class=None) -> dict:
        """A randomised speed brake: RET / 1/2 / FULL 30-50 mm apart, 10-21 N unlock force (commands up to 35 N),
        5-12 mm lift."""
        unlock = float(rng.uniform(10.0, 21.0))
        spacing = float(rng.uniform(0.030, 0.050))
        params = {"positions": ["RET", "1/2", "FULL"], "offsets_m": [0.0, spacing, 2 * spacing],
                  "unlock_force_n": unlock, "lift_m": float(rng.uniform(0.005, 0.012)),
                  "detent_force_n": unlock * float(rng.uniform(0.3, 0.6)),
                  "friction_n": unlock * float(rng.uniform(0.1, 0.25)),
                  "command_force_n": unlock * float(rng.uniform(1.5, 1.65))}
        if fault == "overshoot":
            k0 = int(rng.choice([0, 2]))
            k1 = 1
        else:
            k0 = int(rng.integers(3))
            k1 = int(rng.choice([k for k in range(3) if k != k0]))
        return {"params": params, "state": params["positions"][k0], "action": "set",
                "args": {"position": params["positions"][k1]}, "max_force_n": 50.0}



@hookimpl
def arto_component_types():
    return [SpeedBrake()]
