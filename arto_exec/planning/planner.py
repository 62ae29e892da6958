"""The planner the sequencer calls: joint moves, straight TCP lines, approaches, retracts and the preflight.

Every trajectory is timed, sampled at 500 Hz and the samples themselves are checked before it is returned: what the
robot streams with servoJ is exactly what was checked.
"""

from __future__ import annotations

import time
from typing import Any, Mapping

import numpy as np
import pinocchio as pin
from scipy.interpolate import CubicSpline

from ..components import ApproachSpec
from ..errors import InputError, InputProblem, PlanningError
from ..procedure.model import Cockpit, Component, Procedure
from .collision import DEFAULT_CONTACT_MARGIN_M, DEFAULT_MARGIN_M, Checker, CollisionWorld, cockpit_obstacles
from .ik import IKSolver, IKSolution
from .paths import EdgeChecker, bisection_order, find_path, path_length, sample_selection
from .timing import LINE_ACC_M_S2, LINE_JERK_M_S3, LINE_SPEED_M_S, Limits, Samples, limit_violation, time_path, \
    time_scalar
from .trajectory import ApproachPlan, Trajectory, combine_figures
from .ur5e import JOINT_NAMES, Q_MAX, Q_MIN, UR5e

LINE_KNOT_M = 0.005  # IK knots of a straight TCP line; a cubic spline in between
LINE_TOLERANCE_M = 2e-4  # largest TCP deviation from the straight line allowed between knots
LINE_BRANCH_JUMP_RAD = 0.3  # a larger joint change between knots means the IK left its branch
ROTATION_RADIUS_M = 0.1  # a rotation of the tool counts as this radius times the angle in a line's length
APPROACH_CANDIDATES = 2  # blocked pre-approach solutions tried with RRT-Connect, nearest first
SAMPLING_BOX_RAD = np.pi / 2  # RRT samples within the endpoints' joint box widened by this


ENVELOPE_INSET_M = 0.01  # planned TCP paths keep this far inside the workspace box the supervisor enforces


class Planner:
    def __init__(self, cockpit: Cockpit, *, margin: float = DEFAULT_MARGIN_M, speed_factor: float = 0.25,
                 contact_margin: float = DEFAULT_CONTACT_MARGIN_M, seed: int = 0,
                 q_min: np.ndarray | None = None, q_max: np.ndarray | None = None) -> None:
        self.cockpit = cockpit
        self.margin = float(margin)
        self.contact_margin = float(contact_margin)
        self.speed_factor = float(speed_factor)
        self.limits = Limits.ur5e(speed_factor)
        self.seed = seed
        self.ur = UR5e(cockpit.tcp_offset_m)
        self.q_min = np.maximum(Q_MIN, q_min) if q_min is not None else Q_MIN.copy()
        self.q_max = np.minimum(Q_MAX, q_max) if q_max is not None else Q_MAX.copy()
        self.ik = IKSolver(self.ur, self.q_min, self.q_max)
        self._worlds: dict[tuple, CollisionWorld] = {}

    # ---- the collision world for the current states ---------------------------------------------------------------
    def world(self, states: Mapping[str, Any]) -> CollisionWorld:
        """The collision world with every component where ``states`` puts it (cached per state of the movers)."""
        key = tuple((c.id, str(states.get(c.id, c.state))) for c in self.cockpit.components.values()
                    if c.params.get("offsets_m") is not None)
        if key not in self._worlds:
            obstacles = cockpit_obstacles(self.cockpit, states)
            inset = ENVELOPE_INSET_M
            envelope = (self.cockpit.workspace_min + inset, self.cockpit.workspace_max - inset)
            self._worlds[key] = CollisionWorld(self.ur, obstacles, self.margin, self.contact_margin, envelope)
        return self._worlds[key]

    def _rng(self, rng: np.random.Generator | int | None) -> np.random.Generator:
        if isinstance(rng, np.random.Generator):
            return rng
        return np.random.default_rng(self.seed if rng is None else rng)

    # ---- joint-space moves ----------------------------------------------------------------------------------------
    def move(self, q_start, q_goal, states: Mapping[str, Any], *, rng: np.random.Generator | int | None = None,
             use_planner: bool = True) -> Trajectory:
        """q_start -> q_goal: the straight joint segment when its samples are free, else RRT-Connect + shortcut.

        With ``use_planner`` False a blocked straight segment raises PlanningError with code "straight_blocked".
        """
        return self._move(q_start, q_goal, states, rng=rng, use_planner=use_planner)

    def _move(self, q_start, q_goal, states: Mapping[str, Any], *, rng: np.random.Generator | int | None = None,
              use_planner: bool = True, name_blocked: bool = True) -> Trajectory:
        """``move``; ``name_blocked`` False skips naming the body of a blocked straight segment (the approach
        discards that error and tries the next solution)."""
        t0 = time.perf_counter()
        qa, qb = np.asarray(q_start, float), np.asarray(q_goal, float)
        self._check_limits(qb, "the goal configuration")
        world = self.world(states)
        checker = world.checker()
        for q, what in ((qa, "the start configuration"), (qb, "the goal configuration")):
            if checker.collides(q):
                raise _collision(checker, q, f"at {what}")
        if np.max(np.abs(qb - qa)) < 1e-12:
            c = checker.clearance(qa[None])
            return Trajectory.stationary(qa, c.distance_m, (c.part, c.body), _ms(t0))
        edges = EdgeChecker(world, checker)
        q_hit = edges.quick_hit(qa, qb)  # most blocked segments are found here, before any timing
        if q_hit is None:
            samples = time_path(np.array([qa, qb]), self.limits, self.q_min, self.q_max, JOINT_NAMES)
            sel = sample_selection(world, samples.q, checker.resolution_m)
            hit = _first_hit(checker, samples.q[sel])
            q_hit = None if hit is None else samples.q[sel][hit]
        used_planner = q_hit is not None
        path = np.array([qa, qb])
        if used_planner and not use_planner:
            if not name_blocked:
                raise PlanningError("the straight joint path is blocked", code="straight_blocked")
            raise _collision(checker, q_hit, "on the straight joint path", code="straight_blocked")
        if used_planner:
            gen = self._rng(rng)
            lo, hi = self.sampling_box(qa, qb)
            rejected = []

            def checked_samples(p: list[np.ndarray]) -> tuple[Samples, np.ndarray] | None:
                """The timed 500 Hz samples of p, if they pass the full-resolution check."""
                s = time_path(np.array(p), self.limits, self.q_min, self.q_max, JOINT_NAMES)
                chosen = sample_selection(world, s.q, checker.resolution_m)
                k = _first_hit(checker, s.q[chosen])
                if k is None:
                    return s, chosen
                rejected.append(s.q[chosen][k])
                return None

            found, result, _ = find_path(world, checker, qa, qb, lo, hi, gen, checked_samples)
            if found is None:
                blocked = checker.collisions_at(q_hit)
                body = blocked[0][1] if blocked else "the cockpit"
                raise PlanningError(f"collision with {body}: the straight path is blocked and RRT-Connect found no "
                                    f"collision-free path", code="collision")
            if result is None:  # the fully checked search's samples lie on checked edges: a bug, never stream it
                raise _collision(checker, rejected[-1], "on the sampled trajectory")
            path = np.array(found)
            samples, sel = result
        return self._finish(samples, sel, checker, path, used_planner, t0)

    def sampling_box(self, qa: np.ndarray, qb: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The joint box RRT-Connect samples in: the ends' box widened by SAMPLING_BOX_RAD, within the limits."""
        return (np.maximum(self.q_min, np.minimum(qa, qb) - SAMPLING_BOX_RAD),
                np.minimum(self.q_max, np.maximum(qa, qb) + SAMPLING_BOX_RAD))

    def _finish(self, samples: Samples, sel: np.ndarray, checker: Checker, path: np.ndarray, used_planner: bool,
                t0: float) -> Trajectory:
        problem = limit_violation(samples, self.limits, self.q_min, self.q_max)
        if problem:
            raise PlanningError(f"joint limit: {problem}", code="joint_limit")
        clearance = checker.clearance(samples.q[sel])
        return Trajectory(
            t=samples.t, q=samples.q, qd=samples.qd, qdd=samples.qdd, min_clearance_m=clearance.distance_m,
            path_length_rad=path_length(samples.q), duration_s=float(samples.t[-1]), planning_time_ms=_ms(t0),
            used_planner=used_planner, waypoints=path, closest=(clearance.part, clearance.body),
            checked_samples=len(sel),
        )

    # ---- straight TCP lines ---------------------------------------------------------------------------------------
    def line(self, q_start, p_goal, R_goal, states: Mapping[str, Any], target: str | None = None, *,
             what: str = "the straight line", leaving: bool = False) -> Trajectory:
        """A straight TCP line from where q_start puts the tool to (p_goal, R_goal); ``target`` may be touched.

        ``leaving``: the line backs out along the target's normal (see ``CollisionWorld.checker``).
        """
        t0 = time.perf_counter()
        qa = np.asarray(q_start, float)
        p0, R0 = self.ur.fk(qa)
        p1, R1 = np.asarray(p_goal, float), np.asarray(R_goal, float)
        rot = pin.log3(R0.T @ R1)
        length = max(float(np.linalg.norm(p1 - p0)), ROTATION_RADIUS_M * float(np.linalg.norm(rot)))
        checker = self.world(states).checker(target, leaving=leaving)
        if length < 1e-9:
            c = checker.clearance(qa[None])
            return Trajectory.stationary(qa, c.distance_m, (c.part, c.body), _ms(t0))
        n_knots = max(2, int(np.ceil(length / LINE_KNOT_M)) + 1)
        for _ in range(4):
            knots = self._line_knots(qa, p0, R0, p1, rot, n_knots, what)
            u = np.linspace(0.0, length, n_knots)
            spline = CubicSpline(u, knots, axis=0)
            mid = (u[:-1] + u[1:]) / 2
            tcp = self.ur.tcp_positions_batch(spline(mid))
            ideal = p0 + (mid / length)[:, None] * (p1 - p0)
            if np.max(np.linalg.norm(tcp - ideal, axis=1)) <= LINE_TOLERANCE_M:
                break
            n_knots = 2 * n_knots - 1
        else:
            raise PlanningError(f"unreachable: {what} cannot be followed within "
                                f"{LINE_TOLERANCE_M * 1e3:.1f} mm", code="unreachable")
        samples = self._time_line(spline, length)
        samples.q[0], samples.q[-1] = qa, knots[-1]  # exactly where the arm is and the IK solution of the goal
        sel = sample_selection(checker.world, samples.q, checker.resolution_m)
        hit = _first_hit(checker, samples.q[sel])
        if hit is not None:
            where = f"at the end of {what}" if sel[hit] == len(samples.q) - 1 else f"on {what}"
            raise _collision(checker, samples.q[sel][hit], where)
        return self._finish(samples, sel, checker, knots, False, t0)

    def _line_knots(self, qa, p0, R0, p1, rot, n_knots: int, what: str) -> np.ndarray:
        out = [qa]
        q = qa
        for s in np.linspace(0.0, 1.0, n_knots)[1:]:
            q_next = self.ik.refine(q, p0 + s * (p1 - p0), R0 @ pin.exp3(s * rot), max_iter=30)
            if q_next is None:
                raise PlanningError(f"unreachable: no IK solution along {what}", code="unreachable")
            if np.max(np.abs(q_next - q)) > LINE_BRANCH_JUMP_RAD or self.ik.sigma_min(q_next) < 1e-3:
                raise PlanningError(f"unreachable: {what} passes through a singularity", code="singular")
            self._check_limits(q_next, what)
            out.append(q_next)
            q = q_next
        return np.array(out)

    def _time_line(self, spline: CubicSpline, length: float) -> Samples:
        """Time the path parameter with Ruckig, slowed down until the joint limits hold on the samples."""
        sf = self.speed_factor
        v, a, j = LINE_SPEED_M_S * sf, LINE_ACC_M_S2 * sf, LINE_JERK_M_S3 * sf
        d1, d2 = spline.derivative(1), spline.derivative(2)
        for _ in range(6):
            t, s, sd, sdd = time_scalar(length, v, a, j)
            dq, ddq = d1(s), d2(s)
            samples = Samples(t, spline(s), dq * sd[:, None], ddq * (sd ** 2)[:, None] + dq * sdd[:, None])
            jerk = np.diff(samples.qdd, axis=0) / np.diff(t)[:, None] if len(t) > 1 else np.zeros((1, 6))
            ratio = max(np.max(np.abs(samples.qd) / self.limits.velocity),
                        np.sqrt(np.max(np.abs(samples.qdd) / self.limits.acceleration)),
                        np.cbrt(np.max(np.abs(jerk) / self.limits.jerk)) if len(jerk) else 0.0)
            if ratio <= 1.0:
                return samples
            k = 1.02 * ratio  # time scaling by k divides v, a, j by k, k^2, k^3
            v, a, j = v / k, a / k ** 2, j / k ** 3
        raise PlanningError("trajectory timing failed: the straight line cannot meet the joint limits",
                            code="timing")

    def _check_limits(self, q: np.ndarray, what: str) -> None:
        bad = np.flatnonzero((q < self.q_min - 1e-9) | (q > self.q_max + 1e-9))
        if len(bad):
            k = int(bad[0])
            raise PlanningError(f"joint limit: {what} needs {JOINT_NAMES[k]} at {np.rad2deg(q[k]):.1f} deg, outside "
                                f"[{np.rad2deg(self.q_min[k]):.0f}, {np.rad2deg(self.q_max[k]):.0f}] deg",
                                code="joint_limit")

    # ---- approach and retract -------------------------------------------------------------------------------------
    def tool_pose(self, component: Component, state: Any, spec: ApproachSpec,
                  distance: float) -> tuple[np.ndarray, np.ndarray]:
        """TCP pose ``distance`` out along the normal: z into the panel, x the component x turned by tool_yaw."""
        n = component.normal
        z = -n
        x = component.rotation @ np.array([np.cos(spec.tool_yaw), np.sin(spec.tool_yaw), 0.0])
        R = np.column_stack([x, np.cross(z, x), z])
        return component.contact_point(state) + n * distance, R

    def _ik(self, p, R, q_ref, what: str) -> list[IKSolution]:
        sols, outside = self.ik.solve(p, R, q_ref, self.cockpit.home_q)
        if not sols:
            if outside:
                q = outside[0]
                k = int(np.argmax(np.maximum(self.q_min - q, q - self.q_max)))
                raise PlanningError(f"joint limit: {what} needs {JOINT_NAMES[k]} at {np.rad2deg(q[k]):.1f} deg",
                                    code="joint_limit")
            raise PlanningError(f"unreachable: no IK solution for {what}", code="unreachable")
        regular = [s for s in sols if not s.singular]
        if not regular:
            raise PlanningError(f"unreachable: {what} is at a singularity of the arm", code="singular")
        return regular

    def plan_approach(self, q_start, component: Component, states: Mapping[str, Any],
                      spec: ApproachSpec, *, rng: np.random.Generator | int | None = None) -> ApproachPlan:
        """Joint move to the pre-approach pose, then the straight line in along the normal to the standoff pose."""
        t0 = time.perf_counter()
        q_start = np.asarray(q_start, float)
        state = states.get(component.id, component.state)
        p_pre, R = self.tool_pose(component, state, spec, spec.approach_distance)
        p_so, _ = self.tool_pose(component, state, spec, spec.standoff)
        try:
            candidates = self._ik(p_pre, R, q_start, f"the pre-approach pose of {component.id}")
        except PlanningError:
            self._ik(p_so, R, q_start, f"the standoff pose of {component.id}")  # the standoff pose is the cause
            raise
        free = self.world(states).checker()
        colliding: list[np.ndarray] = []  # named only if every solution fails (naming costs exact distances)
        errors: list[PlanningError] = []
        clear = []
        for sol in candidates:
            if free.collides(sol.q):
                colliding.append(sol.q)
            else:
                clear.append(sol.q)
        # The nearest free pre-approach solution whose straight joint path is free, else the nearest ones through
        # RRT-Connect (a straight check that is blocked costs little: bisection order finds the collision early).
        blocked: list[np.ndarray] = []
        for use_planner, pool in ((False, clear), (True, blocked)):
            for q_pre in pool[: len(pool) if not use_planner else APPROACH_CANDIDATES]:
                try:
                    move = self._move(q_start, q_pre, states, rng=rng, use_planner=use_planner, name_blocked=False)
                    entry = self.line(q_pre, p_so, R, states, target=component.id,
                                      what=f"the entry line to {component.id}")
                except PlanningError as exc:
                    if exc.code == "straight_blocked":
                        blocked.append(q_pre)
                    else:
                        errors.append(exc)
                    continue
                return ApproachPlan(move, entry, q_pre.copy(), entry.q[-1].copy(), _ms(t0))
        if not errors:  # every arm configuration at the pre-approach pose collides: name the nearest one's body
            first = _collision(free, colliding[0], f"at the pre-approach pose of {component.id}")
            raise PlanningError(f"{first.reason}, in all {len(candidates)} arm configurations", code=first.code)
        if errors[0].code == "unreachable":
            self._ik(p_so, R, q_start, f"the standoff pose of {component.id}")
        raise errors[0]

    def plan_retract(self, q_now, component: Component, states: Mapping[str, Any],
                     spec: ApproachSpec) -> Trajectory:
        """Straight out along the normal until the TCP is ``spec.approach_distance`` from the control's plane."""
        q_now = np.asarray(q_now, float)
        p, R = self.ur.fk(q_now)
        out = spec.approach_distance - float((p - component.position) @ component.normal)
        return self.line(q_now, p + component.normal * max(out, 0.0), R, states, target=component.id,
                         what=f"the retract line from {component.id}", leaving=True)

    # ---- preflight --------------------------------------------------------------------------------------------------
    def preflight(self, procedure: Procedure, types: Mapping[str, Any]) -> dict[str, dict[str, Any]]:
        """Plan every step from home (approach, entry, retract, next step, home); InputError lists every failure."""
        cockpit = procedure.cockpit
        states = dict(cockpit.initial_states())
        q = np.asarray(cockpit.home_q, float)
        figures: dict[str, dict[str, Any]] = {}
        problems: list[InputProblem] = []
        for i, step in enumerate(procedure.steps):
            comp = cockpit.components[step.component]
            ct = types[comp.type]
            state = states[comp.id]
            spec = ct.approach(comp, step.action, step.args)
            expects = step.expect == "success" or step.expect == ct.success_class(comp, step.action, step.args,
                                                                                    state)
            after = dict(states)
            if expects:
                after[comp.id] = ct.next_state(comp, step.action, step.args, state)
            try:
                t0 = time.perf_counter()
                ap = self.plan_approach(q, comp, states, spec)
                q_acted = self._after_action(ap.q_standoff, comp, after, spec)
                rt = self.plan_retract(q_acted, comp, after, spec)
                figures[step.id] = combine_figures([ap.move, ap.entry, rt], _ms(t0))
                q = rt.q[-1]
            except PlanningError as exc:
                problems.append(_problem(procedure, i, f"step {step.id}: {exc.reason}"))
            states = after
        if procedure.steps:
            last = procedure.steps[-1]
            try:
                home = self.move(q, cockpit.home_q, states)
                if last.id in figures:
                    figures[last.id]["return_home"] = home.figures()
            except PlanningError as exc:
                problems.append(_problem(procedure, len(procedure.steps) - 1,
                                         f"step {last.id}: return home: {exc.reason}"))
        if problems:
            raise InputError(problems)
        return figures

    def _after_action(self, q_standoff: np.ndarray, comp: Component, states: Mapping[str, Any],
                      spec: ApproachSpec) -> np.ndarray:
        """Where the arm is when the action ends: at the standoff pose of the control's new state (levers move)."""
        p, R = self.tool_pose(comp, states[comp.id], spec, spec.standoff)
        p_now, _ = self.ur.fk(q_standoff)
        if np.linalg.norm(p - p_now) < 1e-9:
            return q_standoff
        return self.line(q_standoff, p, R, states, target=comp.id, what=f"the travel of {comp.id}").q[-1]


def _first_hit(checker: Checker, Q: np.ndarray) -> int | None:
    order = bisection_order(len(Q))
    k = checker.first_collision(Q[order])
    return None if k < 0 else int(order[k])


def _collision(checker: Checker, q: np.ndarray, where: str, code: str = "collision") -> PlanningError:
    hits = checker.collisions_at(q)
    if not hits:
        return PlanningError(f"collision {where} (within the margin)", code=code)
    part, body = hits[0]
    names = {p.name for p in checker.world.parts}
    if body in names:
        return PlanningError(f"collision with {body} {where} (self-collision of the {part})", code=code)
    return PlanningError(f"collision with {body} {where} (robot {part})", code=code)


def _problem(procedure: Procedure, i: int, message: str) -> InputProblem:
    path = ("steps", i, "component")
    if procedure.doc is not None:
        return procedure.doc.problem(path, message)
    return InputProblem(str(procedure.file), 0, 0, f"steps[{i}].component", message)


def _ms(t0: float) -> float:
    return (time.perf_counter() - t0) * 1e3
