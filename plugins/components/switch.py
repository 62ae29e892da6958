"""Toggle switch ("LEVER" in the paper's code): a bat handle pushed over centre between 2 or 3 positions."""

from __future__ import annotations

import math
from typing import Any

from arto_exec.components import ROBOT_FAULTS, ApproachSpec, FaultSpec, PositionedType, position_action
from arto_exec.plugins import hookimpl
from arto_exec.robot.sim.mechanism import Mechanism, Tool, implicit_step

from ._program import Program, limits, move_to

DEFAULT_THROW_DEG = 25.0
DEFAULT_BAT_M = 0.018
BAT_RADIUS_M = 0.003
FINGER_RADIUS_M = 0.005  # the finger tool the program plans its sidestep for
CLEARANCE_M = 0.003  # between finger and bat before the push (covers pose error and part tolerances)
ENGAGE_DEPTH_M = 0.002  # the finger pushes this far below the bat tip
MOVE_FORCE = 12.0  # N, free-space moves (about 18 mm/s)
PUSH_SPEED = 0.015  # m/s
PUSH_TIMEOUT_S = 4.0
STALL_S = 0.4
LIFT_M = 0.004  # above the bat tip after the push
PAST_MIDPOINT = 0.35  # how far past the over-centre point the push goes, as a share of the rest of the throw
STOP_FORCE_RATIO = 2.5  # the bat is against its stop (or jammed): stop pushing
CONTACT_RATIO = 0.12  # of the commanded force: the finger has reached the bat ...
CONTACT_CYCLES = 5  # ... for this many cycles in a row (F/T noise spikes reach 0.8 N in free motion)


class Switch(PositionedType):
    name = "switch"
    description = "toggle switch: over-centre spring between 2 or 3 positions along its x axis"
    classes = {0: "not moved", 1: "moved by one position and engaged", 2: "moved by two positions and engaged"}
    action_name = "toggle"
    target_key = "to"
    actions = {"toggle": position_action("toggle", "push the bat handle to the named position", key="to")}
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

    # ---- geometry shared by the program and the mechanism ----
    def angles(self, component) -> list[float]:
        """Bat angle [rad] of each position, increasing along +x of the component."""
        n = len(self.positions(component))
        step = math.radians(float(component.params.get("throw_angle_deg", DEFAULT_THROW_DEG)))
        return [step * (k - 0.5 * (n - 1)) for k in range(n)]

    def actuate(self, ctx) -> None:
        """Sidestep beside the bat, go down beside it, push it along x over centre, lift clear."""
        comp = ctx.component
        p = comp.params
        force = self.command_force(comp, ctx.args)
        L = float(p.get("bat_length_m", DEFAULT_BAT_M))
        ang = self.angles(comp)
        k0, k1 = self.index_of(comp, ctx.state), self.index_of(comp, ctx.args["to"])
        d = 1.0 if k1 > k0 else -1.0
        tip0 = L * math.sin(ang[k0])
        prog = Program(ctx)
        # below the tip as it stands now (a tilted bat's tip is lower; it only rises on the way to the other side)
        depth = ENGAGE_DEPTH_M + L * (1.0 - math.cos(ang[k0]))
        below = ctx.approach.standoff + depth
        side = tip0 - d * (BAT_RADIUS_M + FINGER_RADIUS_M + CLEARANCE_M)
        move_to(prog, {0: side, 2: 0.0}, force=MOVE_FORCE, timeout_s=3.0)
        move_to(prog, {2: -below}, force=MOVE_FORCE, timeout_s=2.0)
        # push the bat past the midpoint before the target (measured at the finger's height); the over-centre spring
        # takes it the rest of the way, so pushing further would only press it against its stop
        h = L - depth
        mid = 0.5 * (ang[k1 - int(d)] + ang[k1])
        travel = h * (abs(math.tan(mid) - math.tan(ang[k0])) + PAST_MIDPOINT * abs(math.tan(ang[k1]) - math.tan(mid)))
        sel = (1, 0, 0, 0, 0, 0)
        push = [d * force, 0.0, 0.0, 0.0, 0.0, 0.0]
        lim = limits((PUSH_SPEED, 0.0, 0.0), selection=sel)
        x0 = prog.pos()[0]
        x_contact = x_first = None
        touching = 0
        best, k_best, k_start, peak = 0.0, prog.k, prog.k, 0.0
        while (prog.k - k_start) * 0.002 < PUSH_TIMEOUT_S:
            s = prog.cycle(sel, push, lim)
            moved = d * (prog.pos(s)[0] - x0)
            resist = -d * prog.reaction(s)[0]
            peak = max(peak, resist)
            if x_contact is None:
                if resist > CONTACT_RATIO * force:
                    touching += 1
                    x_first = moved if touching == 1 else x_first
                    if touching >= CONTACT_CYCLES:
                        x_contact = x_first  # the bat is reached: from here on it turns with the finger
                elif moved > travel + 3.0 * CLEARANCE_M + 0.01:
                    break  # nothing there
                else:
                    touching = 0
            elif moved - x_contact >= travel or resist > STOP_FORCE_RATIO * force:
                break
            if moved > best + 1e-4:
                best, k_best = moved, prog.k
            elif (prog.k - k_best) * 0.002 > STALL_S:
                break
        prog.hold(25)
        move_to(prog, {2: LIFT_M - ctx.approach.standoff}, force=MOVE_FORCE, timeout_s=2.0)
        prog.hold(50)
        prog.finish()
        # the bat cannot have reached the target unless the finger took it past the target's over-centre point
        to_mid = h * abs(math.tan(mid) - math.tan(ang[k0]))
        past = None if x_contact is None else best - x_contact
        prog.note(pushed_m=round(best, 5), peak_force_n=round(peak, 3), to_midpoint_m=round(to_mid, 5),
                  past_contact_m=None if past is None else round(past, 5))
        if past is None:
            prog.note(failure="the finger never met the bat", untested="the finger never met the bat")
        elif past < to_mid:
            prog.note(failure=f"the push stopped {1e3 * (to_mid - past):.1f} mm short of the over-centre point "
                              f"(peak {peak:.1f} N of {force:.1f} N commanded)")

    def mechanism(self, component, rng, fault):
        return SwitchMechanism(self, component, rng, fault)

    # ---- data generation ----
    sim_nominal_classes = (1, 2)

    def sim_scenario(self, rng, fault=None, target_class=None) -> dict:
        """A randomised toggle (MIL-STD-1472 toggles: 3-15 N at the tip, 20-30 deg throw, 12-25 mm bat)."""
        n = 3 if (target_class == 2 or rng.random() < 0.4) else 2
        names = ["A", "B", "C"][:n]
        throw = float(rng.uniform(2.5, 10.0))
        # mostly the usual 1.8-2.5x margin; one in six near the margin a long tilted bat needs (force mode settles
        # at ~0.8 of its command, the finger pushes below the tip): some of these nominal pushes stall before the
        # over-centre point, the hard failures a validator must see to learn (the label is what the bat did)
        marginal = bool(rng.random() < 1.0 / 6.0)
        command = throw * float(rng.uniform(1.3, 1.8) if marginal else rng.uniform(1.8, 2.5))
        params = {"positions": names, "throw_force_n": throw, "throw_angle_deg": float(rng.uniform(20.0, 30.0)),
                  "bat_length_m": float(rng.uniform(0.012, 0.025)), "command_force_n": command}
        if n == 3 and target_class == 2:
            k0 = int(rng.choice([0, 2]))
            k1 = 2 - k0
        else:
            k0 = int(rng.integers(n))
            choices = [k for k in (k0 - 1, k0 + 1) if 0 <= k < n]
            k1 = int(rng.choice(choices))
        return {"params": params, "state": names[k0], "action": "toggle", "args": {"to": names[k1]},
                "max_force_n": 50.0}


class SwitchMechanism(Mechanism):
    """A bat on a pivot ``bat_length_m`` below its tip, with an over-centre spring between adjacent positions.

    Between two positions the spring torque is ``-T sin(2 pi u)`` (u from 0 at one position to 1 at the next): it
    holds the bat in either, resists up to ``T`` (``throw_force_n`` at the tip) and flips it past the midpoint.
    Hard stops beyond the end positions. The finger pushes the bat's side at the height of the finger tip.
    """

    reach_m = 0.06

    def __init__(self, ct: Switch, component, rng, fault=None) -> None:
        super().__init__(component, rng)
        self.ct = ct
        p = component.params
        self.L = float(p.get("bat_length_m", DEFAULT_BAT_M))
        self.ang = ct.angles(component)
        self.names = ct.positions(component)
        self.drawn = {
            "contact_stiffness_n_m": float(rng.uniform(5e3, 1.5e4)),  # finger, bat, pads in series
            "friction_fraction": float(rng.uniform(0.02, 0.08)),  # pivot, of the throw torque
            "bat_radius_m": float(rng.uniform(0.0025, 0.0035)),
        }
        self.k_c = self.drawn["contact_stiffness_n_m"]
        self.r_b = self.drawn["bat_radius_m"]
        self._set_torque(float(p["throw_force_n"]))
        ret = p.get("spring_return_to")
        self.momentary = self.names.index(str(ret)) if ret is not None and str(ret) in self.names else None
        self.theta = self.ang[self.names.index(str(component.state))]
        self.k_stop = 50.0  # N m/rad, end stops
        self._above = True
        self.start_index = self.index_now()
        self.held_max = self.start_index
        self._held_cycles = 0
        if fault is not None:
            self.set_fault(fault, rng)

    def _set_torque(self, throw_force: float) -> None:
        self.T = throw_force * self.L
        self.friction = self.drawn["friction_fraction"] * self.T

    def spring(self, th: float) -> tuple[float, float]:
        """Resisting torque (positive pushes toward -theta) and its slope."""
        a = self.ang
        if th <= a[0]:
            return self.k_stop * (th - a[0]), self.k_stop
        if th >= a[-1]:
            return self.k_stop * (th - a[-1]), self.k_stop
        for i in range(len(a) - 1):
            if th < a[i + 1]:
                span = a[i + 1] - a[i]
                u = (th - a[i]) / span
                if self.momentary is not None and (i + 1 == self.momentary or i == self.momentary):
                    # toward the momentary position the spring always pushes back to its neighbour
                    sign = 1.0 if i + 1 == self.momentary else -1.0
                    return sign * self.T * (0.3 + 0.7 * (u if sign > 0 else 1.0 - u)), 0.0
                tau = self.T * math.sin(2.0 * math.pi * u)
                return tau, self.T * 2.0 * math.pi / span * math.cos(2.0 * math.pi * u)
        return 0.0, 0.0  # pragma: no cover

    def step(self, tool: Tool):
        u, v, w = self.local(tool.p)
        r = tool.geometry.finger_radius_m + self.r_b
        th = self.theta
        tip_x, tip_z = self.L * math.sin(th), self.L * (math.cos(th) - 1.0)
        over = abs(v) <= r and abs(u - tip_x) < r
        if w > tip_z or not over:
            self._above = w > tip_z
        if over and self._above and w <= tip_z:
            # the finger came down onto the tip: it rests on it (the pivot takes the load)
            self.in_contact = True
            return self.wrench(0.0, 0.0, self.k_c * (tip_z - w))
        if abs(v) > r or w < -self.L or w > tip_z:
            hgt = 0.0
        else:
            hgt = max(w + self.L, 0.2 * self.L)
        side = 0.0
        pen = 0.0
        if hgt > 0.0:
            xb = hgt * math.tan(th)
            side = 1.0 if u > xb else -1.0
            pen = r - abs(u - xb)
        f_c = self.k_c * pen if pen > 0.0 else 0.0
        # the finger on the +x side pushes the bat toward -theta: torque -f_c*h; on the -x side +f_c*h
        tau_drive = -side * f_c * hgt
        k_drive = self.k_c * hgt * hgt if f_c > 0.0 else 0.0
        tau_s, k_s = self.spring(th)
        self.theta = implicit_step(th, tau_drive, k_drive, tau_s, k_s, 0.002, tool.dt, self.friction)
        if f_c > 0.0:
            xb = hgt * math.tan(self.theta)
            pen = r - abs(u - xb)
            f_c = self.k_c * pen if pen > 0.0 else 0.0
        self._track()
        if f_c <= 0.0:
            self.in_contact = False
            return None
        self.in_contact = True
        # force on the finger along +x (finger on the +x side) or -x, applied on its side at the tip height
        return self.wrench(side * f_c, 0.0, 0.0, -side * tool.geometry.finger_radius_m, 0.0, 0.0)

    def index_now(self) -> int | None:
        a = self.ang
        tol = 0.25 * (a[1] - a[0])
        for k, ak in enumerate(a):
            if abs(self.theta - ak) < tol:
                return k
        return None

    def _track(self) -> None:
        k = self.index_now()
        if k is not None and k != self.start_index:
            self._held_cycles += 1
            if self._held_cycles > 25 and abs(k - self.start_index) > abs(self.held_max - self.start_index):
                self.held_max = k
        else:
            self._held_cycles = 0

    def state(self):
        k = self.index_now()
        return None if k is None else self.component.params["positions"][k]

    def reset_trackers(self) -> None:
        self.start_index = self.index_now()
        self.held_max = self.start_index
        self._held_cycles = 0

    def label(self, action, args, state_before) -> int:
        start = self.names.index(str(state_before))
        k = self.index_now()
        if self.momentary is not None and self.held_max is not None:
            k = self.held_max if k is None or abs(self.held_max - start) > abs(k - start) else k
        if k is None:
            return 0
        return min(abs(k - start), 2)

    def restore(self) -> None:
        self.conditions = {}
        self._set_torque(float(self.component.params["throw_force_n"]))

    def set_fault(self, name, rng, context=None) -> None:
        context = context or {}
        command = self.ct.command_force(self.component, context.get("args") or {})
        if name == "stuck":
            self.friction = float(rng.uniform(3.0, 6.0)) * command * self.L
        elif name == "stiff_spring":
            self._set_torque(float(rng.uniform(2.0, 3.0)) * command)  # above the force-mode overshoot
        elif name == "insufficient_force":
            throw = float(self.component.params["throw_force_n"])
            self.conditions = {"force_cap_n": float(rng.uniform(0.3, 0.6)) * throw}
        else:
            raise ValueError(f"switch has no fault {name!r}; known: {sorted(self.ct.faults)}")
        self.fault = name

    def describe(self):
        return {"fault": self.fault, **self.drawn, "throw_torque_nm": self.T, "friction_nm": self.friction,
                **({"force_cap_n": self.conditions["force_cap_n"]} if "force_cap_n" in self.conditions else {})}


@hookimpl
def arto_component_types():
    return [Switch()]
