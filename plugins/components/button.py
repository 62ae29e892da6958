"""Push-button (AUTOBRAKE LO/MED/MAX, ATC keys, ...): pressed along -z of its frame with the finger tool."""

from __future__ import annotations

import math
from typing import Any

from arto_exec.components import ROBOT_FAULTS, ActionSpec, ApproachSpec, ComponentType, FaultSpec, force_arg
from arto_exec.plugins import hookimpl
from arto_exec.robot.sim.mechanism import Mechanism, Tool, implicit_step

from ._program import Program, limits

# ---- actuation program --------------------------------------------------------------------------------------------
HOLD_S = 0.8  # time held after contact when the step gives no hold_s (real recordings: 800-1000 samples)
PRESS_SPEED_LIMIT = 0.05  # m/s along the normal; the admittance sets the actual approach speed (a few mm/s per N)
CONTACT_TIMEOUT_S = 3.0  # nothing touched within this: release and let the validator see an empty press
OVERTRAVEL_M = 0.004  # beyond standoff + travel + this, nothing is there to press: stop
RELEASE_TIMEOUT_S = 0.8
SHORT_PRESS = 0.8  # of the actuation point: a press that went less far past contact cannot have switched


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
            "preload_fraction": {"type": "number", "minimum": 0, "maximum": 0.95,
                                 "description": "spring force at rest, fraction of the actuation force (sim)"},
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

    def actuate(self, ctx) -> None:
        """Push along -z in force mode until contact, hold, pull back until out of contact."""
        comp = ctx.component
        force = self.command_force(comp, ctx.args)
        hold_cycles = int(round(float(ctx.args.get("hold_s", HOLD_S)) / 0.002))
        prog = Program(ctx)
        sel = (0, 0, 1, 0, 0, 0)
        push = [0.0, 0.0, -force, 0.0, 0.0, 0.0]
        lim = limits((0.0, 0.0, PRESS_SPEED_LIMIT), selection=sel)
        threshold = max(0.3 * force, 0.8)
        reach = ctx.approach.standoff + float(comp.params["travel_m"]) + OVERTRAVEL_M
        contact_k = None
        contact_depth = 0.0
        peak = 0.0
        deepest = 0.0
        while True:
            s = prog.cycle(sel, push, lim)
            fn = prog.reaction(s)[2]
            depth = -prog.pos(s)[2]
            peak = max(peak, fn)
            deepest = max(deepest, depth)
            if contact_k is None:
                if fn > threshold:
                    contact_k, contact_depth = prog.k, depth
                elif prog.k * 0.002 > CONTACT_TIMEOUT_S or depth > reach:
                    break
            elif prog.k - contact_k >= hold_cycles:
                break
        pull = [0.0, 0.0, max(2.0, 0.5 * force), 0.0, 0.0, 0.0]
        k_release = prog.k
        while (prog.k - k_release) * 0.002 < RELEASE_TIMEOUT_S:
            s = prog.cycle(sel, pull, lim)
            if prog.reaction(s)[2] < 0.3 * threshold and -prog.pos(s)[2] < contact_depth - 0.0005:
                break
        prog.finish()
        prog.note(contact=contact_k is not None, contact_sample=contact_k, release_sample=k_release,
                  peak_force_n=round(peak, 3), pressed_m=round(deepest - contact_depth, 5))
        # past the first contact the tool travels at least as far as the plunger (the finger and pads only add
        # give), so short of the actuation point the button cannot have switched (nominal presses reach >= 1.08
        # of it in the simulator; 0.8 leaves room for a contact detected after the plunger started to move)
        snap = comp.params.get("snap_at_m")
        if contact_k is None:
            prog.note(failure="the finger never met the button", untested="the finger never met the button")
        elif snap is not None and deepest - contact_depth < SHORT_PRESS * float(snap):
            prog.note(failure=f"the finger went {1e3 * (deepest - contact_depth):.2f} mm past contact; the button "
                              f"actuates at {1e3 * float(snap):.2f} mm")

    def mechanism(self, component, rng, fault):
        return ButtonMechanism(self, component, rng, fault)

    # ---- data generation (arto_exec.robot.sim.datagen) ----
    sim_nominal_classes = (1,)

    def sim_scenario(self, rng, fault=None, target_class=None) -> dict:
        """A randomised button and press. Ranges: MIL-STD-1472 push-buttons (actuation 2.5-12 N, travel 1.5-5 mm);
        commanded force 1.6-2.4x the actuation force, as the cockpit files command it (1.67x, 2x)."""
        travel = float(rng.uniform(1.5e-3, 5e-3))
        f_act = float(rng.uniform(2.5, 12.0))
        latching = bool(rng.random() < 0.5)
        command = min(f_act * float(rng.uniform(1.6, 2.4)), 25.0)
        params = {"travel_m": travel, "snap_at_m": travel * float(rng.uniform(0.45, 0.75)),
                  "actuation_force_n": f_act, "snap_drop": float(rng.uniform(0.2, 0.5)), "latching": latching,
                  "cap_size_m": float(rng.uniform(0.010, 0.024)), "command_force_n": command}
        args = {"hold_s": float(rng.uniform(0.5, 1.0))}
        state = ("on" if rng.random() < 0.5 else "off") if latching else "off"
        return {"params": params, "state": state, "action": "press", "args": args,
                "max_force_n": 50.0}


class ButtonMechanism(Mechanism):
    """Plunger behind a cap, pressed by the finger tool through a compliant series (finger, pads, arm).

    Force profile of the plunger: preload, spring up to the actuation force at ``snap_at_m``, a drop by
    ``snap_drop`` over a fraction of a millimetre (the tactile snap: with the series compliance softer than the
    snap's negative stiffness the plunger jumps and the force on the finger drops at once), a second spring to the
    hard bottom at ``travel_m``. The cap protrudes above the bezel (the panel around it); a finger that misses the
    cap lands on the bezel. The button is actuated when the plunger passes the end of the snap.
    """

    reach_m = 0.05

    def __init__(self, ct: Button, component, rng, fault=None) -> None:
        super().__init__(component, rng)
        self.ct = ct
        p = component.params
        self.travel = float(p["travel_m"])
        self.snap_at = float(p.get("snap_at_m", 0.6 * self.travel))
        self.f_act = float(p["actuation_force_n"])
        self.drop = float(p.get("snap_drop", 0.3))
        self.latching = bool(p.get("latching", False))
        self.half = 0.5 * float(p.get("cap_size_m", 0.015))
        # hidden parameters, drawn (domain randomisation within physical ranges)
        self.drawn = {
            "preload_fraction": float(p.get("preload_fraction", rng.uniform(0.3, 0.8))),  # of f_act, at rest
            "snap_width_m": float(rng.uniform(0.05e-3, 0.12e-3)),  # tactile snaps drop within ~0.1 mm
            "series_stiffness_n_m": float(rng.uniform(6e3, 2e4)),  # finger tool + pads + arm, in series
            "protrusion_m": self.travel + float(rng.uniform(0.5e-3, 1.5e-3)),  # cap top above the bezel
            "friction_fraction": float(rng.uniform(0.02, 0.08)),  # plunger guide, of the actuation force
            "bottom_stiffness_n_m": float(rng.uniform(1.5e5, 3e5)),
            "bezel_stiffness_n_m": float(rng.uniform(3e4, 8e4)),  # finger on the panel (with the series part)
        }
        d = self.drawn
        self.f_pre = d["preload_fraction"] * self.f_act
        self.delta = min(d["snap_width_m"], 0.5 * max(self.travel - self.snap_at, 1e-5))
        self.k_c = d["series_stiffness_n_m"]
        self.protrusion = d["protrusion_m"]
        self.friction = d["friction_fraction"] * self.f_act
        self.k_bot = d["bottom_stiffness_n_m"]
        self.k_bz = min(d["bezel_stiffness_n_m"], self.k_c)
        self.offset_u = 0.0  # fault: the button is mounted off its modelled position
        self.offset_v = 0.0
        self.x = 0.0
        self.value = str(component.state)
        self._rearmed = True
        self.actuations = 0
        self.max_x = 0.0
        if fault is not None:
            self.set_fault(fault, rng)

    # ---- physics ----
    def f_mech(self, x: float) -> tuple[float, float]:
        """Plunger resistance [N] and its slope [N/m] at depth x."""
        xs, d, fa = self.snap_at, self.delta, self.f_act
        if x <= xs:
            k = (fa - self.f_pre) / xs
            return self.f_pre + k * x, k
        if x <= xs + d:
            k = -self.drop * fa / d
            return fa + k * (x - xs), k
        lo = fa * (1.0 - self.drop)
        k2 = 0.5 * fa / max(self.travel - xs - d, 1e-5)
        f = lo + k2 * (min(x, self.travel) - xs - d)
        if x <= self.travel:
            return f, k2
        return f + self.k_bot * (x - self.travel), self.k_bot

    def step(self, tool: Tool):
        u, v, w = self.local(tool.p)
        u -= self.offset_u
        v -= self.offset_v
        r = tool.geometry.finger_radius_m
        c = self.half
        lo_u, hi_u = max(u - r, -c), min(u + r, c)
        lo_v, hi_v = max(v - r, -c), min(v + r, c)
        a_cap = max(0.0, hi_u - lo_u) * max(0.0, hi_v - lo_v) / (4.0 * r * r)
        depth = -w
        if depth + 0.002 < 0.0 and self.x == 0.0:
            self.in_contact = False
            return None
        k_c = self.k_c * a_cap
        f_drive = k_c * (depth - self.x) if (a_cap > 0.0 and depth > self.x) else 0.0
        f_m, k_m = self.f_mech(self.x)
        x_new = implicit_step(self.x, f_drive, k_c if f_drive > 0.0 else 0.0, f_m, k_m, 2.0, tool.dt,
                              self.friction)
        self.x = min(max(x_new, 0.0), self.travel + 0.002)
        if self.x > self.max_x:
            self.max_x = self.x
        self._latch()
        f_cap = k_c * (depth - self.x) if (a_cap > 0.0 and depth > self.x) else 0.0
        pen_b = depth - self.protrusion
        f_bz = self.k_bz * (1.0 - a_cap) * pen_b if pen_b > 0.0 else 0.0
        if f_cap == 0.0 and f_bz == 0.0:
            self.in_contact = False
            return None
        self.in_contact = True
        # points of application relative to the finger axis: the overlap with the cap, the rest on the bezel
        cu = 0.5 * (lo_u + hi_u) - u if a_cap > 0.0 else 0.0
        cv = 0.5 * (lo_v + hi_v) - v if a_cap > 0.0 else 0.0
        f = f_cap + f_bz
        ru = (f_cap * cu - f_bz * cu * a_cap / max(1.0 - a_cap, 1e-9)) / f
        rv = (f_cap * cv - f_bz * cv * a_cap / max(1.0 - a_cap, 1e-9)) / f
        return self.wrench(0.0, 0.0, f, ru, rv, 0.0)

    def _latch(self) -> None:
        if self.x >= self.snap_at + self.delta and self._rearmed:
            self._rearmed = False
            self.actuations += 1
            if self.latching:
                self.value = "off" if self.value == "on" else "on"
        elif self.x < 0.5 * self.snap_at:
            self._rearmed = True

    # ---- bookkeeping ----
    def state(self):
        return self.value

    def reset_trackers(self) -> None:
        self.actuations = 0
        self.max_x = self.x

    def label(self, action, args, state_before) -> int:
        return 1 if self.actuations > 0 else 0

    def restore(self) -> None:
        self.offset_u = self.offset_v = 0.0
        self.conditions = {}
        self.f_act = float(self.component.params["actuation_force_n"])
        self.friction = self.drawn["friction_fraction"] * self.f_act
        self.f_pre = self.drawn["preload_fraction"] * self.f_act

    def set_fault(self, name, rng, context=None) -> None:
        context = context or {}
        command = self.ct.command_force(self.component, context.get("args") or {})
        if name == "stuck":
            self.friction = float(rng.uniform(3.0, 6.0)) * command  # jammed guide
        elif name == "stiff_spring":
            self.f_act = float(rng.uniform(2.0, 3.0)) * command  # above the force-mode overshoot (<= 1.8x)
            self.f_pre = self.drawn["preload_fraction"] * self.f_act
        elif name == "misaligned_bezel":
            r = 0.005  # the finger radius the cockpit is built for; the clearance covers larger fingers
            dist = self.half + r + float(rng.uniform(0.5e-3, 3e-3))
            if rng.random() < 0.5:
                self.offset_u = math.copysign(dist, rng.standard_normal())
                self.offset_v = float(rng.uniform(-self.half, self.half))
            else:
                self.offset_v = math.copysign(dist, rng.standard_normal())
                self.offset_u = float(rng.uniform(-self.half, self.half))
        elif name == "insufficient_force":
            self.conditions = {"force_cap_n": float(rng.uniform(0.3, 0.6)) * self.f_act}
        else:
            raise ValueError(f"button has no fault {name!r}; known: {sorted(self.ct.faults)}")
        self.fault = name

    def describe(self):
        return {"fault": self.fault, **self.drawn, "actuation_force_true_n": self.f_act,
                "friction_n": self.friction, "mount_offset_m": [self.offset_u, self.offset_v],
                **({"force_cap_n": self.conditions["force_cap_n"]} if "force_cap_n" in self.conditions else {})}


@hookimpl
def arto_component_types():
    return [Button()]
