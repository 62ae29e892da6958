"""Edge checks, the envelope test, shortcutting and the lazy search: what makes a planned path short and safe."""

from __future__ import annotations

import numpy as np
import pytest

from arto_exec.planning import Planner
from arto_exec.planning.collision import CollisionWorld
from arto_exec.planning.paths import EdgeChecker, edge_configurations, find_path, path_length, rrt_connect, \
    shortcut
from arto_exec.planning.ur5e import UR5e
from test_planning_support import blocked_scene, plannable_cockpit


@pytest.fixture(scope="module")
def blocked(plugins, tmp_path_factory):
    """A box across the straight joint path from home to the FLAP pre-approach pose: the scene and the ends."""
    scene, qb = blocked_scene(plannable_cockpit(plugins, tmp_path_factory.mktemp("cockpit")), plugins)
    planner = Planner(scene)
    world = planner.world(scene.initial_states())
    qa = np.asarray(scene.home_q, float)
    return (world, world.checker(), qa, qb, *planner.sampling_box(qa, qb))


def test_coarse_then_fine_edge_checks_are_the_checks_of_every_edge_configuration(blocked):
    world, checker, qa, _, _, _ = blocked
    edges, lazy = EdgeChecker(world, checker), EdgeChecker(world, checker, lazy=True)
    rng = np.random.default_rng(1)
    kinds = set()
    for _ in range(60):
        a = qa + rng.normal(0, 0.3, 6)
        if checker.collides(a):
            continue
        b = a + rng.normal(0, 0.5, 6)
        Q = edge_configurations(world, a, b, checker.resolution_m)
        k = checker.first_collision(Q)  # walked in order
        assert edges.free(a, b) == (k < 0)
        reach, whole = edges.free_prefix(a, b)
        assert whole == (k < 0)
        np.testing.assert_array_equal(reach, Q[-1] if k < 0 else Q[max(k - 1, 0)])
        if k < 0:
            assert lazy.free(a, b)  # the lazy check is a subset: it never rejects what the full one passes
        kinds.add(k < 0)
    assert kinds == {True, False}


def test_the_envelope_in_the_broadphase_is_the_tcp_box_test():
    ur = UR5e(0.2)
    envelope = (np.array([-0.6, 0.1, -0.3]), np.array([0.6, 0.9, 0.7]))
    bounded, open_ = CollisionWorld(ur, [], envelope=envelope).checker(), CollisionWorld(ur, []).checker()
    Q = np.random.default_rng(0).uniform(-np.pi, np.pi, (600, 6))
    got = np.array([bounded.collides(q) for q in Q])
    outside = bounded.outside_envelope(Q)
    expected = np.array([open_.collides(q) for q in Q]) | outside
    np.testing.assert_array_equal(got, expected)
    assert 0 < outside.sum() < len(Q)
    q_out = Q[np.flatnonzero(outside & ~np.array([open_.collides(q) for q in Q]))[0]]
    assert bounded.collisions_at(q_out) == [("tcp", "the workspace envelope")]


def test_shortcut_never_lengthens_and_keeps_every_edge_free(blocked):
    world, checker, qa, qb, lo, hi = blocked
    for seed in (0, 1, 2):
        rng = np.random.default_rng(seed)
        edges = EdgeChecker(world, checker)
        raw = rrt_connect(edges, qa, qb, lo, hi, rng)
        path = shortcut(edges, raw, rng, lo, hi)
        assert path_length(np.array(path)) <= path_length(np.array(raw)) + 1e-12
        np.testing.assert_array_equal(path[0], qa)
        np.testing.assert_array_equal(path[-1], qb)
        fresh = EdgeChecker(world, checker)
        assert all(fresh.free(a, b) for a, b in zip(path[:-1], path[1:]))
        assert all(np.all(q >= lo) and np.all(q <= hi) for q in path)
        assert len(path) < len(raw)


def _reject_first():
    """An accept check standing for the sampled re-check that rejects the first (lazy) path it is shown."""
    seen = []

    def accept(path):
        seen.append(path)
        return None if len(seen) == 1 else "checked"

    return accept, seen


def test_a_lazy_path_the_full_check_rejects_is_never_returned(blocked):
    world, checker, qa, qb, lo, hi = blocked
    accept, seen = _reject_first()
    path, result, search = find_path(world, checker, qa, qb, lo, hi, np.random.default_rng(5), accept)
    assert result == "checked" and search.full is not None and len(seen) == 2
    assert path is seen[1]
    full = EdgeChecker(world, checker)
    assert all(full.free(a, b) for a, b in zip(path[:-1], path[1:]))  # the fallback searched with full checks
    again, _, _ = find_path(world, checker, qa, qb, lo, hi, np.random.default_rng(5), _reject_first()[0])
    np.testing.assert_array_equal(np.array(again), np.array(path))  # same seed, same fallback, same path


def test_the_default_check_of_find_path_is_every_edge_at_full_resolution(blocked):
    world, checker, qa, qb, lo, hi = blocked
    path, result, search = find_path(world, checker, qa, qb, lo, hi, np.random.default_rng(5))
    assert result is path and search.lazy.lazy
    full = EdgeChecker(world, checker)
    assert all(full.free(a, b) for a, b in zip(path[:-1], path[1:]))
