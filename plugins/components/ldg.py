"""Landing-gear lever (main panel): pulled out along +z to unlock, moved along x between UP and DOWN, released."""

from __future__ import annotations

from typing import Any

from arto_exec.components import ROBOT_FAULTS, ApproachSpec, FaultSpec, PositionedType, position_action
from arto_exec.plugins import hookimpl

from ._lever import ABRUPT_SPEED, GatedLever


class LandingGear(GatedLever, PositionedType):
    name = "ldg"
    description = "LDG lever: pull-out to unlock, long travel against a spring, locks at UP/DOWN"
    classes = {0: "not pulled enough / not unlocked", 1: "not moved far enough", 2: "correct but released abruptly",
               3: "correct, released gently"}
    reached_classes = frozenset({2})  # released abruptly, but the lever is locked at the commanded position
    actions = {"set": position_action("set", "pull the lever out, move it to UP or DOWN and release it gently")}
    faults = {
        **{
            f.name: f
            for f in (
                FaultSpec("weak_pull", 0, "the pull-out force is below the unlock force"),
                FaultSpec("lock_stuck", 0, "the lock does not release"),
                FaultSpec("short_travel", 1, "the travel is cut short before the lock"),
                FaultSpec("abrupt_release", 2, "the gripper opens before the lever has settled in its lock"),
            )
        },
        **ROBOT_FAULTS,
    }
    params_schema = {
        "type": "object",
        "additionalProperties": False,
        "required": ["positions", "offsets_m", "unlock_force_n", "pull_out_m"],
        "properties": {
            "positions": {"type": "array", "items": {"type": "string"}, "minItems": 2, "maxItems": 2},
            "offsets_m": {"type": "array", "items": {"type": "number"}, "minItems": 2, "maxItems": 2},
            "unlock_force_n": {"type": "number", "minimum": 5, "maximum": 100},
            "pull_out_m": {"type": "number", "minimum": 0.003, "maximum": 0.04},
            "spring_force_n": {"type": "number", "minimum": 0, "maximum": 80},
            "command_force_n": {"type": "number", "exclusiveMinimum": 0, "maximum": 140},
        },
    }
    state_schema = {"type": "string"}
    validator: dict[str, Any] = {
        "target_length": 3000,
        "scaling": "standard",
        "channels": ["Fx", "Fy", "Fz", "dX", "dY", "dZ"],
        "branches": [["Fx", "Fy", "Fz"], ["dX", "dY", "dZ"]],
    }

    def check_component(self, component):
        problems = super().check_component(component)
        if component.params["unlock_force_n"] >= component.max_force_n:
            problems.append((("params", "unlock_force_n"), "unlock force is not below max_force_n"))
        return problems

    def commanded_load(self, component, action, args):
        p = component.params
        return float(args.get("force_n", p.get("command_force_n", 1.3 * p["unlock_force_n"]))), 0.0

    def success_class(self, component, action, args, state) -> int:
        return 3

    def cause(self, class_index, component, action, args):
        if class_index == 2:
            return "lever reached its position but was released abruptly"
        return super().cause(class_index, component, action, args)

    def success_map(self):
        return {"set": "class 3 (correct, released gently); class 2 (released abruptly) is a failure"}

    def approach(self, component, action, args):
        return ApproachSpec(approach_distance=0.06, standoff=0.0, grasp=True)


    LATERAL_SPEED = 0.03  # m/s: the gear lever's long travel in ~3 s, towards the real 2500-3000 sample recordings
    LATERAL_MARGIN_N = 30.0  # a long travel at speed against its spring
    LIFT_KEY = "pull_out_m"
    FRICTION_SHARE = 0.1
    DETENT_SHARE = 0.0  # no detents between UP and DOWN: a spring back to the lock it left

    def lever_params(self, component) -> dict:
        p = super().lever_params(component)
        p["spring"] = float(component.params.get("spring_force_n", 0.3 * p["unlock_force"]))
        return p

    @staticmethod
    def lever_label(mech, start: int, target: int) -> int:
        if not mech.unlocked():
            return 0
        if mech.index_now() != target:
            return 1
        return 2 if mech.seat_speed > ABRUPT_SPEED else 3

    # ---- data generation ----
    sim_nominal_classes = (3,)

    def sim_scenario(self, rng, fault=None, target_class=None) -> dict:
        """A randomised gear lever: 80-120 mm travel UP-DOWN, 15-22 N unlock force (commands up to 36 N: a
        stiff pull overshoots ~1.4x, and the F/T sensor is rated 50 N), 10-25 mm pull-out."""
        unlock = float(rng.uniform(15.0, 22.0))
        travel = float(rng.uniform(0.08, 0.12))
        params = {"positions": ["UP", "DOWN"], "offsets_m": [0.0, travel], "unlock_force_n": unlock,
                  "pull_out_m": float(rng.uniform(0.010, 0.025)),
                  "spring_force_n": unlock * float(rng.uniform(0.2, 0.45)),
                  "command_force_n": unlock * float(rng.uniform(1.5, 1.65))}
        k0 = int(rng.integers(2))
        return {"params": params, "state": params["positions"][k0], "action": "set",
                "args": {"position": params["positions"][1 - k0]},
                "max_force_n": 50.0}



@hookimpl
def arto_component_types():
    return [LandingGear()]
