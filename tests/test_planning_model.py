"""UR5e model, collision geometry, IK and Ruckig sampling: the parts the planner is built from."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from ruckig import InputParameter, Ruckig, Synchronization, Trajectory as RuckigTrajectory

from arto_exec.planning.collision import CollisionWorld, cockpit_obstacles
from arto_exec.planning.ik import IKSolver
from arto_exec.planning.robot_geometry import robot_parts, self_collision_pairs
from arto_exec.planning.timing import Limits, limit_violation, time_path
from arto_exec.planning.ur5e import JOINT_NAMES, Q_MAX, Q_MIN, UR5e
from arto_exec.procedure.load import load_cockpit
from repo_paths import COCKPIT


@pytest.fixture(scope="module")
def cockpit(plugins):
    return load_cockpit(COCKPIT, plugins.component_types)


def test_flange_at_zero_configuration_matches_the_published_ur5e_pose():
    p, R = UR5e().fk(np.zeros(6), frame="flange")
    np.testing.assert_allclose(p, [-0.8172, -0.2329, 0.0628], atol=1e-6)
    np.testing.assert_allclose(np.abs(np.linalg.det(R)), 1.0, atol=1e-12)


def test_batch_kinematics_matches_pinocchio():
    ur = UR5e(0.2)
    Q = np.random.default_rng(4).uniform(-np.pi, np.pi, (40, 6))
    F = ur.joint_frames_batch(Q)
    tcp = ur.tcp_positions_batch(Q)
    for i, q in enumerate(Q):
        for j, M in enumerate(ur.link_placements(q)):
            np.testing.assert_allclose(F[i, j + 1], M.homogeneous, atol=1e-12)
        np.testing.assert_allclose(tcp[i], ur.fk(q)[0], atol=1e-12)


def test_ik_round_trip_finds_the_original_configuration_among_all_branches():
    ur = UR5e(0.2)
    ik = IKSolver(ur, Q_MIN, Q_MAX)
    rng = np.random.default_rng(11)
    for _ in range(25):
        q = rng.uniform([-np.pi, -np.pi, 0.5, -np.pi, 0.3, -np.pi], [np.pi, 0.0, 2.8, np.pi, 2.8, np.pi])
        q[2] *= rng.choice([-1, 1])  # elbow up or down, away from the stretched-arm singularity
        p, R = ur.fk(q)
        sols, _ = ik.solve(p, R, q, np.zeros(6))
        assert sols, "no IK solution for a reachable pose"
        assert np.max(np.abs(sols[0].q - q)) < 1e-5  # the nearest solution is the configuration itself
        for s in sols:  # every solution reaches the pose and respects the limits
            ps, Rs = ur.fk(s.q)
            assert np.linalg.norm(ps - p) < 1e-6 and np.linalg.norm(pin.log3(Rs.T @ R)) < 1e-5
            assert np.all(s.q >= Q_MIN) and np.all(s.q <= Q_MAX)
        assert len(sols) >= 4  # shoulder x wrist branches at least; usually all eight


def test_ik_reports_unreachable_poses_and_respects_narrow_limits():
    ur = UR5e(0.2)
    ik = IKSolver(ur, Q_MIN, Q_MAX)
    sols, outside = ik.solve(np.array([1.5, 0.0, 0.3]), np.eye(3), np.zeros(6), np.zeros(6))
    assert sols == [] and outside == []
    q = np.array([0.3, -1.2, 1.4, -1.5, -1.2, 0.2])
    p, R = ur.fk(q)
    # wrist 3 confined to [-1.0, -0.5] rad: the solution's 0.2 rad (mod 2 pi) is outside
    narrow = IKSolver(ur, np.r_[Q_MIN[:5], -1.0], np.r_[Q_MAX[:5], -0.5])
    sols, outside = narrow.solve(p, R, q, np.zeros(6))
    assert all(-1.0 <= s.q[5] <= -0.5 for s in sols)
    assert all(np.max(np.abs(np.angle(np.exp(1j * (s.q - q))))) > 1e-3 for s in sols)
    assert any(np.max(np.abs(np.angle(np.exp(1j * (o - q))))) < 1e-5 for o in outside)


def test_self_collision_pairs_skip_neighbouring_links_only():
    parts = robot_parts(UR5e(0.2))
    pairs = {frozenset((parts[i].name, parts[j].name)) for i, j in self_collision_pairs(parts)}
    for i, a in enumerate(parts):
        for b in parts[i + 1:]:
            if abs(a.joint - b.joint) <= 1:
                assert frozenset((a.name, b.name)) not in pairs
    assert frozenset(("forearm", "gripper")) in pairs  # the tool can fold back onto the arm
    assert frozenset(("base", "finger_tool")) in pairs
    assert frozenset(("upper_arm", "forearm")) not in pairs  # adjacent links


def test_collision_world_puts_levers_where_their_state_puts_them(cockpit):
    flap = cockpit.components["FLAP"]
    obs = {o.name: o for o in cockpit_obstacles(cockpit, {"FLAP": "FULL"})}
    expected = flap.position + flap.x_axis * 0.100 + flap.rotation @ flap.body_offset
    np.testing.assert_allclose(obs["FLAP"].center, expected, atol=1e-12)
    assert obs["pedestal"].kind == "panel" and obs["FLAP"].panel == "pedestal"


def test_home_pose_is_collision_free_with_margin(cockpit):
    world = CollisionWorld(UR5e(cockpit.tcp_offset_m), cockpit_obstacles(cockpit, cockpit.initial_states()))
    checker = world.checker()
    assert checker.collisions_at(cockpit.home_q) == []
    assert checker.clearance(cockpit.home_q[None]).distance_m > 0.05


def test_clearance_is_the_exact_minimum_distance(cockpit):
    ur = UR5e(cockpit.tcp_offset_m)
    world = CollisionWorld(ur, cockpit_obstacles(cockpit, cockpit.initial_states()))
    checker = world.checker()
    rng = np.random.default_rng(2)
    Q = cockpit.home_q + np.linspace(0, 1, 60)[:, None] * rng.normal(0, 0.6, 6)
    c = checker.clearance(Q)
    gdata = world.geom.createData()
    data = ur.model.createData()
    best = np.inf
    for q in Q:  # brute force: every robot-cockpit pair at every configuration
        pin.computeDistances(ur.model, data, world.geom, gdata, q)
        for k, (a, b) in enumerate(world.pairs):
            if b >= world.n_parts:
                best = min(best, gdata.distanceResults[k].min_distance)
    assert c.distance_m == pytest.approx(best, abs=1e-12)


def test_sampling_reproduces_ruckig_and_respects_limits():
    limits = Limits.ur5e(0.25)
    a, b = np.zeros(6), np.array([1.0, -0.5, 0.3, 0.2, -0.1, 2.0])
    s = time_path(np.array([a, b]), limits, Q_MIN, Q_MAX, JOINT_NAMES)
    assert np.allclose(np.diff(s.t), 0.002) and s.t[0] == 0.0
    np.testing.assert_array_equal(s.q[0], a)
    np.testing.assert_array_equal(s.q[-1], b)
    assert np.all(s.qd[[0, -1]] == 0) and np.all(s.qdd[[0, -1]] == 0)
    # phase synchronization: every sample lies on the straight segment that was checked
    u = (s.q - a) / (b - a)
    assert np.max(np.abs(u - u[:, [0]])) < 1e-12
    otg, inp, ref = Ruckig(6), InputParameter(6), RuckigTrajectory(6)
    inp.current_position, inp.target_position = a.tolist(), b.tolist()
    inp.max_velocity, inp.max_acceleration = limits.velocity.tolist(), limits.acceleration.tolist()
    inp.max_jerk = limits.jerk.tolist()
    inp.synchronization = Synchronization.Phase
    otg.calculate(inp, ref)
    assert s.t[-1] >= ref.duration - 1e-12 and s.t[-1] < ref.duration + 0.002  # rounded up to whole cycles
    assert limit_violation(s, limits, Q_MIN, Q_MAX) is None
    assert np.max(np.abs(s.qd)) == pytest.approx(limits.velocity[5], rel=1e-6)  # the longest joint cruises
