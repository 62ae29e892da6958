"""Rotary knob with detents (FCU ALT/HDG/SPD, ECAM, radio selectors): grasped and turned about its +z axis."""

from __future__ import annotations

import math
from typing import Any

from arto_exec.components import ROBOT_FAULTS, ActionSpec, ApproachSpec, ComponentType, FaultSpec
from arto_exec.plugins import hookimpl
from arto_exec.robot.sim.mechanism import Mechanism, PadGrip, Tool, implicit_step

from ._grasp import abort_ungrasped
from ._program import Program, limits

MAX_DETENTS_PER_ACTION = 3  # the taxonomy distinguishes turns of 1, 2 and 3 states
DEFAULT_DETENT_DEG = 15.0
DEFAULT_DIAMETER_M = 0.02
ENGAGED_TOL = 0.15  # of a detent: closer than this to a detent angle means engaged
TYPICAL_PAD_TORSION = 10.0  # N m/rad, the middle of the simulated grasps (ToolGeometry)

# ---- actuation program --------------------------------------------------------------------------------------------
GRIP_FORCE = 0.4  # Hand-E force fraction (about 85 N)
GRIP_SPEED = 0.6
TURN_SPEED = 0.35  # rad/s limit about the normal
CLAMP_HOLD_S = 0.3  # recorded hold after the grasp, before turning (as the real "clamp then" recordings)
STOP_SHORT = 0.1  # of a detent: stop turning this short of the target, the detent pulls the knob in
TURN_TIMEOUT_PER_DETENT_S = 3.0
STALL_S = 0.4
SETTLE_S = 0.4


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

    def detent_angle(self, component) -> float:
        p = component.params
        return math.radians(float(p.get("detent_angle_deg", 360.0 / p["detents"] if not p.get("end_stops", True)
                                        else DEFAULT_DETENT_DEG)))

    def actuate(self, ctx) -> None:
        """Close the gripper on the knob, turn it in torque mode by n detents, let it settle, open."""
        comp = ctx.component
        n = int(ctx.args["detents"])
        torque = self.command_torque(comp, ctx.args)
        step = self.detent_angle(comp)
        sign = 1.0 if n > 0 else -1.0
        robot = ctx.robot
        robot.gripper.move(1.0, GRIP_SPEED, GRIP_FORCE)  # blocks until the fingers stop on the knob
        prog = Program(ctx)
        if not robot.gripper.object_detected():  # closed on nothing: turning the wrist would turn no knob
            abort_ungrasped(prog, "knob cap")
            return
        prog.hold(int(CLAMP_HOLD_S / 0.002))
        # only the rotation is compliant: against the stiff grasp the force loop would ring on the other axes
        sel = (0, 0, 0, 0, 0, 1)
        turn = [0.0, 0.0, 0.0, 0.0, 0.0, sign * torque]
        lim = limits((0.0, 0.0, 0.0), (0.0, 0.0, TURN_SPEED), selection=sel)
        goal = (abs(n) - STOP_SHORT) * step
        best, k_best, peak = 0.0, prog.k, 0.0
        k0 = prog.k
        while (prog.k - k0) * 0.002 < abs(n) * TURN_TIMEOUT_PER_DETENT_S + 1.0:
            s = prog.cycle(sel, turn, lim)
            turned = sign * prog.turned(s)
            peak = max(peak, abs(prog.reaction_torque_z(s)))
            if turned >= goal:
                break
            if turned > best + 0.002:
                best, k_best = turned, prog.k
            elif (prog.k - k_best) * 0.002 > STALL_S:
                break
        prog.hold(int(SETTLE_S / 0.002))
        robot.force_mode_stop()
        grasped = bool(robot.gripper.object_detected())
        robot.gripper.move(0.0, 1.0, GRIP_FORCE)
        prog.finish()
        turned = sign * prog.turned()
        prog.note(turned_rad=round(turned, 4), peak_torque_nm=round(peak, 4), grasped=grasped,
                  detent_rad=round(step, 5), detents=abs(n))
        # the wrist leads the knob (the pads twist under the detent torque): short of the middle of the last
        # detent, the knob cannot have reached it (nominal turns stop 0.07-0.10 detent short of the full angle)
        if turned < (abs(n) - 0.5) * step:
            prog.note(failure=f"the tool turned {math.degrees(turned):.1f} deg of the "
                              f"{math.degrees(abs(n) * step):.1f} deg commanded")

    def mechanism(self, component, rng, fault):
        return KnobMechanism(self, component, rng, fault)

    # ---- data generation ----
    sim_nominal_classes = (1, 2, 3)

    def sim_scenario(self, rng, fault=None, target_class=None) -> dict:
        """A randomised rotary selector (MIL-STD-1472: 0.1-0.7 N m detents; 8-45 deg spacing)."""
        endless = bool(rng.random() < 0.5)
        # fine detents make the pads' twist as large as a detent: the overturn conditions are drawn on coarser ones
        # log-uniform: as many fine (8-15 deg, the FCU's) as coarse selectors, where a turn by n or n + 1/2 detents
        # differs least
        lo = 20.0 if fault in ("overturn_1_2", "overturn_2_3") else 8.0
        step_deg = float(math.exp(rng.uniform(math.log(lo), math.log(45.0))))
        count = int(round(360.0 / step_deg)) if endless else int(rng.integers(4, 12))
        if endless:
            step_deg = 360.0 / count
        detent = float(rng.uniform(0.1, 0.7))
        params = {"detents": count, "detent_angle_deg": step_deg, "detent_torque_nm": detent,
                  "friction_nm": float(rng.uniform(0.01, 0.15)) * detent, "end_stops": not endless,
                  "command_torque_nm": detent * float(rng.uniform(1.7, 2.4)),
                  "diameter_m": float(rng.uniform(0.015, 0.035))}
        if target_class in (1, 2, 3):
            mag = target_class
        elif fault == "overturn_1_2":
            mag = 1
        elif fault == "overturn_2_3":
            mag = int(rng.integers(1, 3))
        else:
            mag = int(rng.integers(1, MAX_DETENTS_PER_ACTION + 1))
        sign = 1 if rng.random() < 0.5 else -1
        if endless:
            state = int(rng.integers(count))
        else:
            lo, hi = (0, count - 1 - mag) if sign > 0 else (mag, count - 1)
            if hi < lo:
                sign, lo, hi = -sign, mag, count - 1
            state = int(rng.integers(lo, hi + 1))
        return {"params": params, "state": state, "action": "rotate", "args": {"detents": sign * mag},
                "max_force_n": 30.0, "max_torque_nm": max(2.0, 3.0 * params["command_torque_nm"])}


class KnobMechanism(Mechanism):
    """A knob on a shaft with a detent spring (-T sin(2 pi theta / step)), Coulomb friction, optional end stops.

    The gripper's rubber pads hold the cap compliantly (torsion, and translation against the fixed shaft) and slip
    when the torque exceeds their friction. Angles are absolute: position k sits at k * step.
    """

    reach_m = 0.05

    def __init__(self, ct: Knob, component, rng, fault=None) -> None:
        super().__init__(component, rng)
        self.ct = ct
        p = component.params
        self.step_angle = self.declared_step = ct.detent_angle(component)
        self.count = int(p["detents"])
        self.end_stops = bool(p.get("end_stops", True))
        self.radius = 0.5 * float(p.get("diameter_m", DEFAULT_DIAMETER_M))
        self.drawn = {
            "bearing_damping_nms": float(rng.uniform(0.002, 0.006)),
            "cap_height_m": float(rng.uniform(0.008, 0.015)),  # graspable height of the cap
        }
        self.theta = int(component.state) * self.step_angle
        self.phase = 0.0
        self.grip = PadGrip()
        self._phi0 = 0.0
        self.theta_start = self.theta
        self.slip_cap: float | None = None
        self.restore()
        if fault is not None:
            self.set_fault(fault, rng)

    def restore(self) -> None:
        p = self.component.params
        self.T = float(p["detent_torque_nm"])
        self.friction = float(p.get("friction_nm", 0.1 * self.T))
        self.slip_cap = None
        self.step_angle = self.declared_step  # the declared knob again, at the detent nearest to where it is
        self.phase = 0.0
        self.theta = round(self.theta / self.declared_step) * self.declared_step

    def detent(self, th: float) -> tuple[float, float]:
        a = 2.0 * math.pi / self.step_angle
        tau = self.T * math.sin(a * (th - self.phase))
        k = self.T * a * math.cos(a * (th - self.phase))
        if self.end_stops:
            hi = (self.count - 1) * self.declared_step
            if th < 0.0:
                tau += 20.0 * th
                k += 20.0
            elif th > hi:
                tau += 20.0 * (th - hi)
                k += 20.0
        return tau, k

    def grip_width(self, tool: Tool):
        u, v, w = self.local(tool.p)
        if math.hypot(u, v) < self.radius and -self.drawn["cap_height_m"] < w < 0.005:
            return 2.0 * self.radius
        return None

    def step(self, tool: Tool):
        loc = self.local(tool.p)
        phi = self.tool_angle(tool.R)
        was = self.grip.engaged
        held = self.grip.update(tool, loc, (0.0, 0.0, 0.0), phi, self.theta,
                                between=was or self.grip_width(tool) is not None)
        if held and not was:
            self._phi0 = phi
        if not held:
            self.in_contact = False
            tau_s, k_s = self.detent(self.theta)
            before = self.theta
            self.theta = implicit_step(self.theta, 0.0, 0.0, tau_s, k_s, self.drawn["bearing_damping_nms"],
                                       tool.dt, self.friction)
            self.awake = abs(self.theta - before) > 1e-9
            return None
        self.in_contact = True
        g = tool.geometry
        # torsion of the pads: the tool angle (plus the anchor) drags the knob
        k_r = g.pad_torsion_nm_rad
        target = _wrap(phi + self.grip.angle_anchor, self.theta)
        tau_s, k_s = self.detent(self.theta)
        self.theta = implicit_step(self.theta, k_r * (target - self.theta), k_r, tau_s, k_s,
                                   self.drawn["bearing_damping_nms"], tool.dt, self.friction)
        tau = k_r * (target - self.theta)
        limit = self.grip.torque_limit(tool, self.radius)
        if self.slip_cap is not None:
            limit = min(limit, self.slip_cap)
        if abs(tau) > limit:  # the pads slip on the cap
            tau = math.copysign(limit, tau)
            self.grip.angle_anchor = self.theta + tau / k_r - phi
        # the shaft is fixed: the pads' translational spring pulls the tool back to the cap centre
        # the pads hold the cap at a point fixed to the tool: a TCP off the knob axis swings that point around the
        # fixed shaft as it turns, which the fingers take by bending (the softer stiffness, in both directions)
        _, ky, kz = self.grip.stiffness(tool)
        kx = ky
        a = self.grip.anchor
        d = phi - self._phi0
        c, sn = math.cos(d), math.sin(d)
        ax, ay = c * a[0] - sn * a[1], sn * a[0] + c * a[1]
        return self.wrench(-kx * (loc[0] + ax), -ky * (loc[1] + ay), -kz * (loc[2] + a[2]), 0.0, 0.0, 0.0, -tau)

    # ---- bookkeeping ----
    def position_float(self) -> float:
        return (self.theta - self.phase) / self.step_angle

    def state(self):
        f = self.position_float()
        k = round(f)
        if abs(f - k) > ENGAGED_TOL:
            return None
        return k % self.count if not self.end_stops else int(k)

    def reset_trackers(self) -> None:
        self.theta_start = self.theta

    def label(self, action, args, state_before) -> int:
        n = int(args.get("detents", 1)) if args else 1
        f = (self.theta - self.theta_start) / self.step_angle * (1.0 if n >= 0 else -1.0)
        k = round(f)
        if abs(f - k) <= ENGAGED_TOL:
            return 0 if k <= 0 else min(k, 3)
        if f < 1.0:
            return 0
        return 4 if f < 2.0 else 5

    def set_fault(self, name, rng, context=None) -> None:
        context = context or {}
        args = context.get("args") or {}
        command = self.ct.command_torque(self.component, args)
        if name == "stiff_detent":
            self.T = float(rng.uniform(1.3, 2.0)) * command
        elif name in ("overturn_1_2", "overturn_2_3"):
            # a knob that is not the one the cockpit model declares (detents closer than declared), worn detent
            # springs on a sticky bearing: the turn the program makes ends between two detents and the knob stays
            n = abs(int(args.get("detents", 1)))
            k = 1 if name == "overturn_1_2" else 2
            self.T *= 0.5
            self.friction = float(rng.uniform(0.85, 1.0)) * self.T
            # once the tool stops, the pads stay twisted by what the sticky bearing holds back: about half the
            # torque that kept the knob turning (a middle pad torsion assumed)
            lag = 0.5 * (self.T + self.friction) / TYPICAL_PAD_TORSION
            turn = (n - STOP_SHORT) * self.declared_step - lag
            self.step_angle = turn / (k + 0.5 + float(rng.uniform(-0.08, 0.08)))
            self.phase = self.theta  # its detents sit where this knob is now, at the other spacing
        elif name == "slipping_grasp":
            self.slip_cap = float(rng.uniform(0.3, 0.6)) * self.T  # oily cap: the pads cannot pass the detent
        else:
            raise ValueError(f"knob has no fault {name!r}; known: {sorted(self.ct.faults)}")
        self.fault = name

    def describe(self):
        return {"fault": self.fault, **self.drawn, "detent_torque_true_nm": self.T, "friction_nm": self.friction,
                "slip_torque_cap_nm": self.slip_cap, "detent_angle_true_rad": self.step_angle}


def _wrap(angle: float, near: float) -> float:
    """``angle`` plus the multiple of 2 pi that brings it closest to ``near``."""
    return angle + 2.0 * math.pi * round((near - angle) / (2.0 * math.pi))


@hookimpl
def arto_component_types():
    return [Knob()]
