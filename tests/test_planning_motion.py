"""Planned motions are what the robot may stream: collision-free at every millisecond, within the joint limits."""

from __future__ import annotations

import numpy as np
import pytest

from arto_exec.errors import PlanningError
from arto_exec.planning import ApproachPlan, Planner, Trajectory
from arto_exec.planning.timing import Limits
from test_planning_support import DenseChecker, blocked_scene, plannable_cockpit

MARGIN = 0.01


@pytest.fixture(scope="module")
def cockpit(plugins, tmp_path_factory):
    return plannable_cockpit(plugins, tmp_path_factory.mktemp("cockpit"))


@pytest.fixture(scope="module")
def approaches(cockpit, plugins):
    """Approach, retract and approach spec of every component of the demo cockpit, from the home pose."""
    planner = Planner(cockpit, margin=MARGIN, speed_factor=0.25)
    states = cockpit.initial_states()
    out = {}
    for comp in cockpit.components.values():
        ct = plugins.component_types[comp.type]
        spec = ct.approach(comp, next(iter(ct.actions)), {})
        plan = planner.plan_approach(cockpit.home_q, comp, states, spec)
        out[comp.id] = (plan, planner.plan_retract(plan.q_standoff, comp, states, spec), spec)
    return out


def assert_within_limits(traj: Trajectory, limits: Limits) -> None:
    tol = 1e-9
    assert np.all(np.abs(traj.qd) <= limits.velocity + tol)
    assert np.all(np.abs(traj.qdd) <= limits.acceleration + tol)
    # what the robot actually executes: the streamed positions, differentiated
    if len(traj.q) > 1:
        v = np.diff(traj.q, axis=0) / 0.002
        assert np.all(np.abs(v) <= limits.velocity * 1.001 + tol)
    assert np.all(traj.q >= -2 * np.pi) and np.all(traj.q <= 2 * np.pi)
    assert np.all(np.abs(traj.q[:, 2]) <= np.pi)


def test_every_component_approach_passes_the_dense_check(cockpit, approaches):
    states = cockpit.initial_states()
    free = DenseChecker(cockpit, states, margin=MARGIN)
    for cid, (plan, retract, _) in approaches.items():
        near = DenseChecker(cockpit, states, margin=MARGIN, target=cid)
        assert len(free.colliding(plan.move.q)) == 0, (cid, "move")
        assert len(near.colliding(plan.entry.q)) == 0, (cid, "entry")
        assert len(near.colliding(retract.q)) == 0, (cid, "retract")
        assert plan.move.min_clearance_m >= MARGIN and plan.entry.min_clearance_m > 0


def test_dense_check_sees_the_contact_the_planner_allows_only_on_the_line(cockpit, approaches):
    states = cockpit.initial_states()
    plan = approaches["FCU_ALT"][0]  # grasped: the finger tool ends on the knob cap
    assert len(DenseChecker(cockpit, states, margin=MARGIN).colliding(plan.entry.q[-1:])) == 1
    assert len(DenseChecker(cockpit, states, margin=MARGIN, target="FCU_ALT").colliding(plan.entry.q[-1:])) == 0


def test_samples_respect_the_scaled_joint_limits(cockpit, approaches):
    limits = Limits.ur5e(0.25)
    for plan, retract, _ in approaches.values():
        for traj in (plan.move, plan.entry, retract):
            assert_within_limits(traj, limits)
            assert np.allclose(np.diff(traj.t), 0.002)
            assert np.all(traj.qd[[0, -1]] == 0)  # starts and ends at rest


def test_approach_ends_at_the_standoff_pose_with_the_tool_into_the_panel(cockpit, approaches):
    planner = Planner(cockpit)
    for cid, (plan, _, spec) in approaches.items():
        comp = cockpit.components[cid]
        p, R = planner.ur.fk(plan.q_standoff)
        np.testing.assert_allclose(p, comp.contact_point() + comp.normal * spec.standoff, atol=1e-6)
        np.testing.assert_allclose(R[:, 2], -comp.normal, atol=1e-6)
        np.testing.assert_allclose(R[:, 0], comp.x_axis, atol=1e-6)  # tool_yaw 0 for the built-in types
        np.testing.assert_array_equal(plan.move.q[-1], plan.entry.q[0])
        np.testing.assert_array_equal(plan.move.q[0], cockpit.home_q)
        fig = plan.figures()
        assert fig["path_length_rad"] > 0 and fig["duration_s"] > 0 and fig["planning_time_ms"] > 0


def test_entry_and_retract_are_straight_tcp_lines_along_the_normal(cockpit, approaches):
    planner = Planner(cockpit)
    for cid, (plan, retract, spec) in approaches.items():
        comp = cockpit.components[cid]
        for traj in (plan.entry, retract):
            tcp = planner.ur.tcp_positions_batch(traj.q)
            off = tcp - tcp[0]
            lateral = off - np.outer(off @ comp.normal, comp.normal)
            assert np.max(np.linalg.norm(lateral, axis=1)) < 3e-4, cid
            R0 = planner.ur.fk(traj.q[0])[1]
            assert all(np.allclose(planner.ur.fk(q)[1], R0, atol=1e-6) for q in traj.q[:: max(1, len(traj.q) // 20)])
        out = (planner.ur.fk(retract.q[-1])[0] - comp.contact_point()) @ comp.normal
        assert out == pytest.approx(spec.approach_distance, abs=1e-6)


def test_an_obstacle_across_the_straight_path_forces_the_planner(cockpit, plugins):
    blocked, q_pre = blocked_scene(cockpit, plugins)
    planner = Planner(blocked, seed=3)
    states = blocked.initial_states()
    with pytest.raises(PlanningError, match="collision with obstacle"):
        planner.move(blocked.home_q, q_pre, states, use_planner=False)
    traj = planner.move(blocked.home_q, q_pre, states)
    assert traj.used_planner and len(traj.waypoints) >= 3
    assert len(DenseChecker(blocked, states, margin=MARGIN).colliding(traj.q)) == 0
    assert_within_limits(traj, planner.limits)
    np.testing.assert_array_equal(traj.q[0], blocked.home_q)
    np.testing.assert_array_equal(traj.q[-1], q_pre)
    assert traj.min_clearance_m >= MARGIN


def test_the_planner_is_deterministic_for_a_seed(cockpit, plugins):
    blocked, q_pre = blocked_scene(cockpit, plugins)
    states = blocked.initial_states()
    a = Planner(blocked, seed=7).move(blocked.home_q, q_pre, states)
    b = Planner(blocked, seed=0).move(blocked.home_q, q_pre, states, rng=np.random.default_rng(7))
    np.testing.assert_array_equal(a.q, b.q)
    np.testing.assert_array_equal(a.waypoints, b.waypoints)
    c = Planner(blocked, seed=8).move(blocked.home_q, q_pre, states)
    assert len(DenseChecker(blocked, states, margin=MARGIN).colliding(c.q)) == 0


def test_a_lever_that_moved_is_an_obstacle_where_it_stands(cockpit, plugins):
    planner = Planner(cockpit)
    comp = cockpit.components["FLAP"]
    spec = plugins.component_types["flap"].approach(comp, "set", {})
    states = cockpit.initial_states()
    for position in ("0", "FULL"):
        moved = {**states, "FLAP": position}
        plan = planner.plan_approach(cockpit.home_q, comp, moved, spec)
        p, _ = planner.ur.fk(plan.q_standoff)
        np.testing.assert_allclose(p, comp.contact_point(position), atol=1e-6)
        # the old place of the handle is free, the new one is the obstacle the arm must keep its margin to
        assert len(DenseChecker(cockpit, moved, margin=MARGIN).colliding(plan.move.q)) == 0


def test_home_move_and_stationary_move(cockpit, approaches):
    planner = Planner(cockpit)
    states = cockpit.initial_states()
    plan, retract, _ = approaches["SPEED_BRAKE"]
    home = planner.move(retract.q[-1], cockpit.home_q, states)
    np.testing.assert_array_equal(home.q[-1], cockpit.home_q)
    still = planner.move(cockpit.home_q, cockpit.home_q, states)
    assert len(still.q) == 1 and still.duration_s == 0.0 and still.path_length_rad == 0.0
    assert isinstance(plan, ApproachPlan)


def test_a_goal_inside_a_panel_is_refused_with_the_body_named(cockpit):
    planner = Planner(cockpit)
    pedestal = next(p for p in cockpit.panels if p.id == "pedestal")
    R_down = np.diag([1.0, -1.0, -1.0])
    sols, _ = planner.ik.solve(pedestal.center, R_down, cockpit.home_q, cockpit.home_q)  # the tool in the box
    with pytest.raises(PlanningError, match=r"collision with pedestal at the goal configuration \(robot finger"):
        planner.move(cockpit.home_q, sols[0].q, cockpit.initial_states())


def test_the_arm_can_always_back_out_of_a_press(cockpit, approaches):
    """An actuation may end nearer the panel than the contact margin; the retract must still get the arm out."""
    planner = Planner(cockpit)
    states = cockpit.initial_states()
    plan, _, spec = approaches["AUTOBRAKE_LO"]
    comp = cockpit.components["AUTOBRAKE_LO"]
    p_deep, R = planner.tool_pose(comp, "off", spec, -0.005)  # pressed 5 mm: the tip 1 mm from the panel face
    with pytest.raises(PlanningError, match="collision with main_panel at the end of"):
        planner.line(plan.q_pre, p_deep, R, states, target=comp.id)
    q_deep = planner.ik.refine(plan.q_standoff, p_deep, R)
    retract = planner.plan_retract(q_deep, comp, states, spec)
    out = (planner.ur.fk(retract.q[-1])[0] - comp.contact_point()) @ comp.normal
    assert out == pytest.approx(spec.approach_distance, abs=1e-6)
    assert len(DenseChecker(cockpit, states, margin=MARGIN).colliding(retract.q[-1:])) == 0
