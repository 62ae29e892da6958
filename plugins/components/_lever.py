"""Gated levers (FLAP, landing gear, speed brake): the shared mechanism and actuation program.

Mechanism, in the component frame: the handle sits at lateral travel ``s`` (along x, metres from the component's
position; the positions are at ``offsets_m``) and lift ``h`` (along +z, out of the panel). At every position there
is a gate slot: seated in it (h = 0) the lever cannot move sideways; it must first be lifted (pulled out) against a
preloaded spring (60 % of the unlock force at rest, the full unlock force where it clears) past the gate plate,
``h_plate`` = 85 % of the lift, before it travels. Between slots it rides on the plate; released over a slot (or
on the chamfered lead-in beside it) it drops in and locks. Lateral travel meets Coulomb friction, detent bumps centred
on the positions and, for the landing gear, a spring back towards the lock it left. Hard stops a little beyond the
end positions. The gripper's rubber pads hold the handle compliantly (``PadGrip``).

Program: close the gripper, pull (force mode along +z) until the lever is clear of its gate, push sideways (force
along x at a speed limit, still pulling) to the target offset, lower it gently into the gate by ramping the pull
down while holding x, open the gripper.
"""

from __future__ import annotations

import math
from typing import Any

from arto_exec.robot.sim.mechanism import Mechanism, PadGrip, Tool, implicit_step

from ._grasp import abort_ungrasped
from ._program import Program, limits

PLATE = 0.85  # gate plate height, fraction of the lift
GATE_HALF_M = 0.0015  # half width of a gate slot
STOP_MARGIN_M = 0.003  # end stops beyond the first and last positions
SEATED = 0.3  # lift fraction below which the lever counts as seated
ABRUPT_SPEED = 0.05  # m/s: seating faster than this is an abrupt release (class 2 of the landing gear)
K_STOP = 2e5  # N/m, seat, plate, walls, end stops
K_WALL = 5e4
WALL_M = 0.002  # how far past a slot's edge its wall acts (further out, the plate holds the lever up instead)
CHAMFER_M = 0.003  # lead-in chamfer on the upper half of each slot wall
V_SLOPE = 0.2  # the slot's floor rises this much per metre off its centre: the spring centres a seated lever

# ---- program ------------------------------------------------------------------------------------------------------
GRIP_FORCE = 0.5
PULL_SPEED = 0.02  # m/s
PULL_TIMEOUT_S = 3.0
PULL_STALL_S = 0.15
PULL_CREEP_M = 3e-4  # less than this in PULL_STALL_S counts as no longer rising
OVERPULL_M = 0.0015  # the TCP goes this far past the lift: the handle lags it by the pads' give
STALL_S = 0.5
BLOCKED = 0.8  # of the lateral force: the lever is against something, stop pushing
GRASP_STIFFNESS = 1.2e4  # N/m, nominal give of the Hand-E pads + printed fingertips (the tool's own figure)
MAX_GIVE_M = 0.003
SEAT_S = 0.5  # pull ramped down over this: the lever goes into its gate at a few mm/s
HOLD_S = 0.2
SEAT_TIMEOUT_S = 2.0
SEATED_M = 0.001  # within this of its starting depth the lever is back in a gate
SHORT_TRAVEL = 0.9  # of the travel to the target: less is a move cut short (nominal moves reach 1.00-1.01)
TRAVEL_TOL_M = 0.0001  # stop this short of the target: under one cycle of travel at the lateral speed limit


class LeverMechanism(Mechanism):
    reach_m = 0.20

    def __init__(self, ct: Any, component: Any, rng: Any, fault: str | None, *, unlock_force: float, lift: float,
                 friction: float, detent: float, spring: float = 0.0) -> None:
        super().__init__(component, rng)
        self.ct = ct
        self.declared = [float(v) for v in component.params["offsets_m"]]
        self.names = [str(p) for p in component.params["positions"]]
        self.nominal = {"unlock_force": unlock_force, "lift": lift, "friction": friction, "detent": detent,
                        "spring": spring}
        self.drawn = {
            "handle_width_m": float(rng.uniform(0.010, 0.020)),
            "lift_damping_per_n": float(rng.uniform(1.5, 3.0)),  # N s/m per N of unlock force: snaps in at ~0.3 m/s
            "lateral_damping_n_s_m": float(rng.uniform(20.0, 60.0)),
        }
        self.grip = PadGrip()
        self.target: int | None = None
        self.gates = list(self.declared)
        self._ends = (min(self.gates) - STOP_MARGIN_M, max(self.gates) + STOP_MARGIN_M)
        k0 = self.names.index(str(component.state))
        self.s = self.gates[k0]
        self.h = 0.0
        self.obstacle: float | None = None
        self.restore()
        self.reset_trackers()
        if fault is not None:
            self.set_fault(fault, rng)

    def restore(self) -> None:
        n = self.nominal
        self.unlock, self.lift = n["unlock_force"], n["lift"]
        self.friction, self.detent, self.spring = n["friction"], n["detent"], n["spring"]
        self.obstacle = None
        self.conditions = {}
        self.target = None
        if self.gates != self.declared:  # back to the declared gates, in the slot the lever is nearest to
            k = self.nearest(self.s)
            self.gates = list(self.declared)
            self._ends = (min(self.gates) - STOP_MARGIN_M, max(self.gates) + STOP_MARGIN_M)
            self.s = self.gates[k]

    # ---- geometry ----
    def nearest(self, s: float) -> int:
        best, dist, k = 0, math.inf, 0
        for g in self.gates:
            d = abs(s - g)
            if d < dist:
                best, dist = k, d
            k += 1
        return best

    def grip_width(self, tool: Tool):
        u, v, w = self.local(tool.p)
        if abs(u - self.s) < 0.01 and abs(v) < 0.5 * self.drawn["handle_width_m"] + 0.002 and abs(w - self.h) < 0.01:
            return self.drawn["handle_width_m"]
        return None

    # ---- forces the lever resists with (positive pushes towards -s / -h) and their slopes ----
    def chamfer(self, d: float) -> float:
        """Height of the gate plate's edge at lateral offset ``d`` from a slot: the upper half of each slot wall is
        chamfered over ``CHAMFER_M`` (the lead-in that guides a lever dropping into its gate)."""
        plate = PLATE * self.lift
        out = abs(d) - GATE_HALF_M
        if out <= 0.0:
            return 0.0
        return plate * (0.5 + 0.5 * min(out / CHAMFER_M, 1.0))

    def resist_h(self, s: float, h: float, d: float | None = None) -> tuple[float, float]:
        """(force, slope) along h; ``d``: ``s`` minus its nearest gate, if the caller has it."""
        plate = PLATE * self.lift
        # the spring rises to the unlock force where the lever clears the plate, then stays there
        if h < plate:
            k_spring = 0.4 * self.unlock / plate
            f, k = self.unlock * 0.6 + k_spring * h, k_spring
        else:
            f, k = self.unlock, 0.0
        if d is None:
            d = s - self.gates[self.nearest(s)]
        ad = abs(d)
        if ad > GATE_HALF_M:
            if h >= 0.5 * plate:  # deeper in, the slot's walls stop it (resist_s)
                floor = self.chamfer(d)
                if h < floor:
                    f += K_STOP * (h - floor)
                    k += K_STOP
        else:  # the slot's V-shaped floor
            floor = V_SLOPE * ad
            if h < floor:
                f += K_STOP * (h - floor)
                k += K_STOP
        if h < 0.0:  # also under a lever pressed into a slot's wall: it cannot sink into the panel
            f += K_STOP * h
            k += K_STOP
        top = self.lift + 0.004
        if h > top:
            f += K_STOP * (h - top)
            k += K_STOP
        return f, k

    def resist_s(self, s: float, h: float, d: float | None = None) -> tuple[float, float, float]:
        """(force, slope, Coulomb friction) along s; ``d``: ``s`` minus its nearest gate, if the caller has it."""
        f, k = 0.0, 0.0
        g = self.gates
        if d is None:
            d = s - g[self.nearest(s)]
        in_slot = abs(d) <= GATE_HALF_M
        plate = PLATE * self.lift
        out = abs(d) - GATE_HALF_M
        if h < 0.5 * plate:
            if 0.0 < out < WALL_M:  # inside a slot, pushed against its side wall
                f += K_WALL * math.copysign(out, d)
                k += K_WALL
            elif in_slot and h < V_SLOPE * abs(d):  # on the V floor: the load slides it to the centre
                f += K_STOP * (V_SLOPE * abs(d) - h) * V_SLOPE * math.copysign(1.0, d)
                k += K_STOP * V_SLOPE * V_SLOPE
        elif 0.0 < out < CHAMFER_M and h < self.chamfer(d):
            # on the chamfer: the load on the edge pushes the lever sideways into its slot
            slope = 0.5 * plate / CHAMFER_M
            f += K_STOP * (self.chamfer(d) - h) * slope * math.copysign(1.0, d)
            k += K_STOP * slope * slope
        if h >= plate and self.detent > 0.0:
            for i in range(len(g) - 1):
                lo, hi = (g[i], g[i + 1]) if g[i] < g[i + 1] else (g[i + 1], g[i])
                if lo <= s <= hi:
                    span = hi - lo
                    u = (s - lo) / span
                    f += self.detent * math.sin(2.0 * math.pi * u)
                    k += self.detent * 2.0 * math.pi / span * math.cos(2.0 * math.pi * u)
                    break
        if self.spring > 0.0 and not in_slot:
            d = s - self.s_start
            travel = max(abs(g[-1] - g[0]), 1e-3)
            f += math.copysign(self.spring * (0.5 + 0.5 * min(abs(d) / travel, 1.0)), d)
        lo, hi = self._ends
        if s < lo:
            f += K_STOP * (s - lo)
            k += K_STOP
        elif s > hi:
            f += K_STOP * (s - hi)
            k += K_STOP
        if self.obstacle is not None:
            side = math.copysign(1.0, self.obstacle - self.s_start)
            past = (s - self.obstacle) * side
            if past > 0.0:
                f += K_STOP * past * side
                k += K_STOP
        fric = self.friction if h >= plate or not in_slot else 0.0
        return f, k, fric

    # ---- the step ----
    def step(self, tool: Tool):
        grip = self.grip
        if tool.grip_force <= 0.0 and not grip.engaged and not self.awake:
            self._track(self.h, tool.dt)
            return None  # not held, at rest: nothing moves
        loc = self.local(tool.p)
        s, h = self.s, self.h
        held = grip.update(tool, loc, (s, 0.0, h), between=grip.engaged or self.grip_width(tool) is not None)
        dt = tool.dt
        drawn = self.drawn
        b_h = drawn["lift_damping_per_n"] * self.unlock
        b_s = drawn["lateral_damping_n_s_m"]
        h_before = h
        d = s - self.gates[self.nearest(s)]  # s does not change before resist_s: one gate look-up for both
        if held:
            kx, ky, kz = grip.stiffness(tool)
            tx, ty, tz = grip.target(loc)
            f_h, k_h = self.resist_h(s, h, d)
            h = self.h = implicit_step(h, kz * (tz - h), kz, f_h, k_h, b_h, dt)
            f_s, k_s, fric = self.resist_s(s, h, d)
            s = self.s = implicit_step(s, kx * (tx - s), kx, f_s, k_s, b_s, dt, fric)
            force = grip.limit(tool, [kx * (tx - s), ky * (ty - 0.0), kz * (tz - h)], loc, (s, 0.0, h))
            self.awake = False
            wrench = self.wrench(-force[0], -force[1], -force[2])
        else:
            f_h, k_h = self.resist_h(s, h, d)
            h = self.h = implicit_step(h, 0.0, 0.0, f_h, k_h, b_h, dt)
            f_s, k_s, fric = self.resist_s(s, h, d)
            s_before = s
            s = self.s = implicit_step(s, 0.0, 0.0, f_s, k_s, b_s, dt, fric)
            self.awake = abs(h - h_before) > 1e-9 or abs(s - s_before) > 1e-9
            wrench = None
        self._track(h_before, dt)
        self.in_contact = held
        return wrench

    def _track(self, h_before: float, dt: float) -> None:
        h = self.h
        if h > self.max_h:
            self.max_h = h
        travel = abs(self.s - self._gate_start)
        if travel > self.max_travel:
            self.max_travel = travel
        if h_before > h and h_before >= SEATED * self.lift > h:
            speed = (h_before - h) / dt
            if speed > self.seat_speed:
                self.seat_speed = speed
        if self.fault == "abrupt_release" and not self._released and self.target is not None:
            if abs(self.s - self.gates[self.target]) < GATE_HALF_M and self.h > 0.5 * PLATE * self.lift:
                self._released = True
                self.conditions["gripper_opens"] = True

    # ---- bookkeeping ----
    def index_now(self) -> int | None:
        if self.h >= SEATED * self.lift:
            return None
        # seated means in a slot: low down, the only places are the slots and the elastic give of their walls
        k = self.nearest(self.s)
        return k if abs(self.s - self.gates[k]) <= GATE_HALF_M + WALL_M else None

    def state(self):
        k = self.index_now()
        return None if k is None else self.component.params["positions"][k]

    def reset_trackers(self) -> None:
        self.s_start = self.s
        self._gate_start = self.gates[self.nearest(self.s)]  # the centre of the slot it starts in
        self.max_h = self.h
        self.max_travel = 0.0
        self.seat_speed = 0.0
        self._released = False

    def unlocked(self) -> bool:
        """Cleared its gate: rose to the plate's top, or got past its slot's chamfer onto the plate (a lever the
        plate carries a few µm below its top has cleared the gate too; one that slid onto its own chamfer and fell
        back has not)."""
        return self.max_h >= PLATE * self.lift or self.max_travel > GATE_HALF_M + CHAMFER_M

    def label(self, action, args, state_before) -> int:
        start = self.names.index(str(state_before))
        target = self.ct.target_index(self.component, args or {}, start)
        return self.ct.lever_label(self, start, target)

    def set_fault(self, name, rng, context=None) -> None:
        context = context or {}
        args = context.get("args") or {}
        start = self.nearest(self.s)
        target = self.ct.target_index(self.component, args, start)
        self.target = target
        command = self.ct.command_force(self.component, args)
        if name in ("gate_stuck", "lock_stuck"):
            self.unlock = float(rng.uniform(2.0, 4.0)) * command
        elif name in ("weak_pull", "not_unlocked"):
            self.conditions = {"force_cap_n": float(rng.uniform(0.3, 0.7)) * self.unlock}
        elif name == "short_travel":
            a, b = self.gates[start], self.gates[target]
            self.obstacle = a + float(rng.uniform(0.3, 0.7)) * (b - a)
        elif name == "abrupt_release":
            pass  # the pads let go once the lever is over its target lock, still pulled out (see _track)
        elif name == "overshoot":
            # the detents are closer together than the cockpit model has them: the travel to the declared target
            # carries the lever over it, into the next position
            f = float(rng.uniform(0.45, 0.55))
            s0 = self.gates[start]
            self.gates = [s0 + (g - s0) * f for g in self.declared]
            self._ends = (min(self.gates) - STOP_MARGIN_M, max(self.gates) + STOP_MARGIN_M)
            self.s = self.gates[start]
        else:
            raise ValueError(f"{self.ct.name} has no fault {name!r}; known: {sorted(self.ct.faults)}")
        self.fault = name

    def describe(self) -> dict:
        return {"fault": self.fault, **self.drawn, "unlock_force_true_n": self.unlock, "lift_m": self.lift,
                "friction_n": self.friction, "detent_force_n": self.detent, "spring_force_n": self.spring,
                "gates_true_m": list(self.gates), "obstacle_m": self.obstacle,
                "max_lift_m": self.max_h, "max_travel_m": self.max_travel, "seat_speed_m_s": self.seat_speed,
                **({"force_cap_n": self.conditions["force_cap_n"]} if "force_cap_n" in self.conditions else {})}


class GatedLever:
    """What the three gated-lever types share (mixed into their ``PositionedType``): the program, the mechanism
    and the sizing helpers. A type sets the class figures below and ``lever_label`` (``lever_params`` reads them
    from its params) and ``lever_label``."""

    LATERAL_SPEED = 0.02  # m/s
    LATERAL_MARGIN_N = 5.0  # pushed this much harder than the lever resists (sets the travel speed)
    UNLOCK_KEY = "unlock_force_n"  # params key of the force that clears the gate
    LIFT_KEY = "lift_m"  # params key of the travel that clears it
    FRICTION_SHARE = 0.15  # default friction_n, of the unlock force
    DETENT_SHARE = 0.3  # default detent_force_n, of the unlock force

    def lever_params(self, component: Any) -> dict[str, float]:
        p = component.params
        unlock = float(p[self.UNLOCK_KEY])
        return {"unlock_force": unlock, "lift": float(p[self.LIFT_KEY]),
                "friction": float(p.get("friction_n", self.FRICTION_SHARE * unlock)),
                "detent": float(p.get("detent_force_n", self.DETENT_SHARE * unlock)),
                "spring": float(p.get("spring_force_n", 0.0))}

    def command_force(self, component: Any, args: dict) -> float:
        return self.commanded_load(component, None, args)[0]

    def target_index(self, component: Any, args: dict, start: int) -> int:
        """Index of the commanded position; without one, the next position (the way a fault is sized)."""
        target = args.get(self.target_key) if args else None
        if target is not None and str(target) in self.positions(component):
            return self.index_of(component, target)
        return start + 1 if start + 1 < len(self.positions(component)) else start - 1

    def lateral_force(self, component: Any) -> float:
        p = self.lever_params(component)
        return 1.8 * (p["friction"] + p["detent"]) + p["spring"] + self.LATERAL_MARGIN_N

    def actuate(self, ctx: Any) -> None:
        comp = ctx.component
        actuate_lever(ctx, force=self.command_force(comp, ctx.args), lift=self.lever_params(comp)["lift"],
                      lateral_force=self.lateral_force(comp), lateral_speed=self.LATERAL_SPEED)

    def mechanism(self, component: Any, rng: Any, fault: str | None) -> LeverMechanism:
        p = self.lever_params(component)
        return LeverMechanism(self, component, rng, fault, unlock_force=p["unlock_force"], lift=p["lift"],
                              friction=p["friction"], detent=p["detent"], spring=p["spring"])


def actuate_lever(ctx: Any, *, force: float, lift: float, lateral_force: float, lateral_speed: float) -> None:
    """Pull out/up until clear of the gate, move to the target offset, lower gently into the gate, release."""
    comp = ctx.component
    ct = ctx.ctype
    offsets = [float(v) for v in comp.params["offsets_m"]]
    k0 = ct.index_of(comp, ctx.state)
    k1 = ct.index_of(comp, ctx.args[ct.target_key])
    dx = offsets[k1] - offsets[k0]
    d = 1.0 if dx > 0 else -1.0
    robot = ctx.robot
    robot.gripper.move(1.0, 0.6, GRIP_FORCE)
    grasped = bool(robot.gripper.object_detected())
    prog = Program(ctx)
    if not grasped:  # the fingers closed on nothing: pulling now would only move the arm
        abort_ungrasped(prog, "handle")
        return
    # 1. pull until clear of the gate
    sel = (0, 0, 1, 0, 0, 0)
    pull = [0.0, 0.0, force, 0.0, 0.0, 0.0]
    lim = limits((0.0, 0.0, PULL_SPEED), selection=sel)
    # pull as far as the lever goes: to the lift plus the pads' give, or until it stops rising past 90 % of it
    z_best, k_best, unlocked = 0.0, 0, False
    while prog.k * 0.002 < PULL_TIMEOUT_S:
        z = prog.pos(prog.cycle(sel, pull, lim))[2]
        if z >= lift + OVERPULL_M:
            unlocked = True
            break
        if z > z_best + PULL_CREEP_M:
            z_best, k_best = z, prog.k
        elif (prog.k - k_best) * 0.002 > PULL_STALL_S and z >= 0.9 * lift:
            unlocked = True  # it only creeps now, against the rising spring
            break
    moved = 0.0
    if unlocked:
        # 2. travel with the lift held where it is (pulling on would ring against the lever's top stop)
        sel = (1, 0, 0, 0, 0, 0)
        push = [d * lateral_force, 0.0, 0.0, 0.0, 0.0, 0.0]
        lim = limits((lateral_speed, 0.0, 0.0), selection=sel)
        x0 = prog.pos()[0]
        k_start = k_best = prog.k
        best = 0.0
        timeout = abs(dx) / lateral_speed * 2.0 + 1.0
        while (prog.k - k_start) * 0.002 < timeout:
            s = prog.cycle(sel, push, lim)
            moved = d * (prog.pos(s)[0] - x0)
            resist = -d * prog.reaction(s)[0]
            # the handle trails the TCP by the grasp's give under the force it takes to move it
            give = min(max(resist, 0.0) / GRASP_STIFFNESS, MAX_GIVE_M)
            if moved >= abs(dx) - TRAVEL_TOL_M + give or resist > BLOCKED * lateral_force:
                break
            if moved > best + 2e-4:
                best, k_best = moved, prog.k
            elif (prog.k - k_best) * 0.002 > STALL_S:
                break
    # 3. lower it into the gate: hold x, ramp the pull down from what holds the lever now to nothing, so its own
    # spring takes it in at the pace the tool follows
    sel = (0, 0, 1, 0, 0, 0)
    lim = limits((0.0, 0.0, PULL_SPEED), selection=sel)
    start = max(-prog.reaction()[2], 0.0)
    n = int(SEAT_S / 0.002)
    wrench = [0.0] * 6
    for i in range(n):
        wrench[2] = start * (1.0 - (i + 1) / n)
        prog.cycle(sel, wrench, lim)
    # ... and follow it in until it sits at its original depth (seated) or stops moving, then a short hold
    wrench[2] = 0.0
    k_start = k_best = prog.k
    best = prog.pos()[2]
    while (prog.k - k_start) * 0.002 < SEAT_TIMEOUT_S:
        z = prog.pos(prog.cycle(sel, wrench, lim))[2]
        if z < SEATED_M:
            break
        if z < best - 2e-4:
            best, k_best = z, prog.k
        elif (prog.k - k_best) * 0.002 > 0.2:
            break
    prog.hold(int(HOLD_S / 0.002))
    robot.force_mode_stop()
    robot.gripper.move(0.0, 1.0, GRIP_FORCE)
    prog.finish()
    prog.note(grasped=grasped, unlocked=unlocked, moved_m=round(moved, 5), travel_m=round(abs(dx), 5))
    # what the TCP itself says (the handle follows it within the pads' give, a few mm at most)
    if not unlocked:
        prog.note(failure=f"the lever did not rise clear of its gate (pulled out {1e3 * z_best:.1f} mm of "
                          f"{1e3 * lift:.1f} mm)")
    elif moved < SHORT_TRAVEL * abs(dx):
        prog.note(failure=f"the lever travelled {1e3 * moved:.1f} mm of the {1e3 * abs(dx):.1f} mm to its target")
