"""Checking resolution, joint-space edges, the sampled-trajectory re-check, RRT-Connect and shortcutting.

Resolution: consecutive checked configurations differ by at most 1 deg on every joint and no point of the robot
(the TCP included) moves more than the checker's resolution between them (5 mm in free motion, 1 mm on the lines at
the panel). The displacement bound (travel of each part's box corners or capsule ends, plus capsule radius times
link rotation: ``CollisionWorld.displacement_bound``) is measured on a pre-sampling at 1 deg and each interval is
subdivided in proportion to joint travel; over 1 deg a point's path is a circular arc to within 1e-4 of its chord
and its speed changes by a few per cent, which the 5 % slack below covers. No point is then farther than half
the resolution from a checked position, and the checker adds that half to the margin (``collision.Checker``), so the
margin holds everywhere in between.

Search (``find_path``): lazy RRT-Connect and shortcutting on the 1 deg configurations only, the result checked at
the full resolution, and a fully checked search where that check fails.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Any, Callable

import numpy as np

from .collision import Checker, CollisionWorld

RES_JOINT_RAD = np.deg2rad(1.0)
RES_SLACK = 0.95
RRT_STEP_RAD = 0.4  # longest tree edge (largest joint change)
RRT_MAX_NODES = 4000
SHORTCUT_TRIES = 24  # random shortcuts between points of the path
VIA_SAMPLES = 32  # single-via paths drawn in the informed set
TIGHTEN_ROUNDS = 3  # passes pulling the via points taut
TIGHTEN_STEPS = 3  # bisection halvings per via point and pass
TIGHTEN_MIN_GAIN = 0.002  # a pass gaining less than this fraction of the length ends the pulling
QUICK_CHECKS = 16  # coarse configurations tried before a straight move is timed


def _subdivide(s0: np.ndarray, parts: np.ndarray) -> np.ndarray:
    """Parameters splitting each interval [s0[k], s0[k+1]] into parts[k] equal pieces, end included."""
    starts = np.repeat(s0[:-1], parts)
    width = np.repeat(np.diff(s0) / parts, parts)
    offset = np.arange(parts.sum()) - np.repeat(np.cumsum(parts) - parts, parts)
    return np.concatenate([starts + width * offset, s0[-1:]])


def resolution_weights(world: CollisionWorld, Q: np.ndarray, resolution_m: float) -> np.ndarray:
    """Per interval of Q (N, 6), how many resolution steps it spans (1.0 = exactly at the resolution)."""
    disp = world.displacement_bound(Q) / (resolution_m * RES_SLACK)
    joint = np.max(np.abs(np.diff(Q, axis=0)), axis=1) / RES_JOINT_RAD
    return np.maximum(disp, joint)


def edge_configurations(world: CollisionWorld, qa: np.ndarray, qb: np.ndarray, resolution_m: float) -> np.ndarray:
    """The configurations of the straight joint-space edge qa -> qb that are checked (both ends included)."""
    d = qb - qa
    n0 = max(1, int(np.ceil(np.max(np.abs(d)) / RES_JOINT_RAD)))
    s0 = np.linspace(0.0, 1.0, n0 + 1)
    parts = np.maximum(1, np.ceil(resolution_weights(world, qa + s0[:, None] * d, resolution_m)).astype(int))
    return qa + _subdivide(s0, parts)[:, None] * d


@lru_cache(maxsize=1024)
def bisection_order(n: int) -> np.ndarray:
    """0..n-1 with the ends first, then midpoints of ever finer halvings: collisions are found early."""
    if n <= 2:
        return np.arange(n)
    order = [0, n - 1]
    seen = np.zeros(n, bool)
    seen[[0, n - 1]] = True
    step = n - 1
    while step > 1:
        half = step / 2
        mids = np.unique(np.round(np.arange(half, n - 1, step)).astype(int))
        new = mids[~seen[mids]]
        seen[new] = True
        order += new.tolist()
        step = half
    rest = np.flatnonzero(~seen)
    out = np.array(order + rest.tolist())
    out.setflags(write=False)
    return out


def sample_selection(world: CollisionWorld, q: np.ndarray, resolution_m: float) -> np.ndarray:
    """Indices of the 2 ms samples q (N, 6) that are checked: consecutive ones within the resolution.

    The bound is measured between samples about 1 deg apart and spread over the samples in between in proportion
    to their joint travel; every sample is selected where one sample alone spans the resolution.
    """
    n = len(q)
    if n <= 2:
        return np.arange(n)
    step = np.max(np.abs(np.diff(q, axis=0)), axis=1)
    travel = np.concatenate([[0.0], np.cumsum(step)])
    marks = np.unique(np.concatenate([[0], np.searchsorted(travel, np.arange(RES_JOINT_RAD, travel[-1],
                                                                             RES_JOINT_RAD)), [n - 1]]))
    w_coarse = resolution_weights(world, q[marks], resolution_m)
    span = np.maximum(travel[marks[1:]] - travel[marks[:-1]], 1e-15)
    interval = np.searchsorted(marks, np.arange(n - 1), side="right") - 1
    w = w_coarse[interval] * step / span[interval]
    W = np.concatenate([[0.0], np.cumsum(w)])
    w_max = float(w.max()) if len(w) else 0.0
    if w_max >= 1.0:  # a single sample spans the resolution: check them all
        return np.arange(n)
    targets = np.arange(0.0, W[-1], 1.0 - w_max)
    picked = np.searchsorted(W, targets, side="right") - 1
    return np.unique(np.concatenate([picked, [n - 1]]))


@dataclass
class EdgeChecker:
    """Edge checks against one checker, with counters for the benchmark.

    Coarse to fine: the configurations 1 deg apart along the edge are checked first (they need no kinematics,
    and most blocked edges are found among them), then the ones the displacement bound adds between them; both
    sets together are ``edge_configurations``.

    ``lazy``: only the coarse configurations are checked. The search uses that as a filter; what it finds is
    checked at the full resolution afterwards (``find_path``), so nothing lazy is ever streamed.
    """

    world: CollisionWorld
    checker: Checker
    lazy: bool = False
    edges: int = 0
    configurations: int = 0

    def _coarse(self, qa: np.ndarray, qb: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        n0 = max(1, int(np.ceil(np.max(np.abs(qb - qa)) / RES_JOINT_RAD)))
        s0 = np.linspace(0.0, 1.0, n0 + 1)
        return s0, qa + s0[:, None] * (qb - qa)

    def _fine(self, qa: np.ndarray, qb: np.ndarray, s0: np.ndarray, coarse: np.ndarray) -> tuple[np.ndarray,
                                                                                                 np.ndarray]:
        """The configurations the displacement bound adds between the coarse ones, and where each coarse one
        falls in ``edge_configurations`` order."""
        parts = np.maximum(1, np.ceil(resolution_weights(self.world, coarse, self.checker.resolution_m)).astype(int))
        at = np.concatenate([[0], np.cumsum(parts)])
        fine = qa + _subdivide(s0, parts)[:, None] * (qb - qa)
        return np.delete(fine, at, axis=0), at

    def quick_hit(self, qa: np.ndarray, qb: np.ndarray, n: int = QUICK_CHECKS) -> np.ndarray | None:
        """A colliding configuration among the first ``n`` coarse ones in bisection order, or None: a cheap test
        that finds most blocked edges before the exact check of a whole edge or trajectory."""
        _, coarse = self._coarse(qa, qb)
        Q = coarse[bisection_order(len(coarse))[:n]]
        k = self.checker.first_collision(Q)
        self.configurations += len(Q) if k < 0 else k + 1
        return None if k < 0 else Q[k]

    def free(self, qa: np.ndarray, qb: np.ndarray) -> bool:
        """Whether the whole edge is free (each set checked in bisection order: a blocked edge is found early)."""
        self.edges += 1
        s0, coarse = self._coarse(qa, qb)
        k = self.checker.first_collision(coarse[bisection_order(len(coarse))])
        if k >= 0:
            self.configurations += k + 1
            return False
        self.configurations += len(coarse)
        if self.lazy:
            return True
        extra, _ = self._fine(qa, qb, s0, coarse)
        k = self.checker.first_collision(extra[bisection_order(len(extra))])
        self.configurations += len(extra) if k < 0 else k + 1
        return k < 0

    def free_prefix(self, qa: np.ndarray, qb: np.ndarray) -> tuple[np.ndarray, bool]:
        """The last free configuration of the edge walked from qa (qa itself if the first step is blocked), and
        whether the whole edge is free; configurations are checked in order, up to the first collision."""
        self.edges += 1
        s0, coarse = self._coarse(qa, qb)
        kc = self.checker.first_collision(coarse)
        m = len(coarse) if kc < 0 else kc + 1  # the coarse configurations up to the first blocked one
        self.configurations += m
        if m < 2:
            return coarse[0], False
        if self.lazy:
            return coarse[m - 1 if kc < 0 else m - 2], kc < 0
        extra, at = self._fine(qa, qb, s0[:m], coarse[:m])
        ke = self.checker.first_collision(extra)
        self.configurations += len(extra) if ke < 0 else ke + 1
        order = np.delete(np.arange(at[-1] + 1), at)  # position of each extra configuration along the edge
        first = min(order[ke] if ke >= 0 else np.inf, at[kc] if kc >= 0 else np.inf)
        if not np.isfinite(first):
            return coarse[-1], True
        first = int(first)
        if first == 0:
            return coarse[0], False
        prev = first - 1  # the configuration before the first collision, coarse or extra
        j = np.searchsorted(at, prev)
        return (coarse[j] if j < len(at) and at[j] == prev else extra[np.searchsorted(order, prev)]), False


class _Tree:
    def __init__(self, root: np.ndarray, capacity: int) -> None:
        self.nodes = np.empty((capacity, 6))
        self.parent = np.full(capacity, -1, dtype=int)
        self.nodes[0] = root
        self.size = 1

    def nearest(self, q: np.ndarray) -> int:
        d = self.nodes[: self.size] - q
        return int(np.argmin(np.einsum("ij,ij->i", d, d)))

    def add(self, q: np.ndarray, parent: int) -> int:
        self.nodes[self.size] = q
        self.parent[self.size] = parent
        self.size += 1
        return self.size - 1

    def add_edge(self, q_from: int, q_to: np.ndarray) -> int:
        """Add q_to under node q_from, with intermediate nodes every RRT_STEP_RAD (a denser tree to grow from)."""
        a = self.nodes[q_from]
        n = max(1, int(np.ceil(np.max(np.abs(q_to - a)) / RRT_STEP_RAD)))
        i = q_from
        for k in range(1, n + 1):
            if self.size >= len(self.nodes):
                break
            i = self.add(a + (q_to - a) * (k / n), i)
        return i

    def branch(self, i: int) -> list[np.ndarray]:
        out = []
        while i >= 0:
            out.append(self.nodes[i])
            i = self.parent[i]
        return out


def _steer(q_from: np.ndarray, q_to: np.ndarray) -> np.ndarray:
    d = q_to - q_from
    m = np.max(np.abs(d))
    return q_to.copy() if m <= RRT_STEP_RAD else q_from + d * (RRT_STEP_RAD / m)


def rrt_connect(edges: EdgeChecker, qa: np.ndarray, qb: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                rng: np.random.Generator, max_nodes: int = RRT_MAX_NODES) -> list[np.ndarray] | None:
    """Bidirectional RRT-Connect (Kuffner & LaValle 2000) in the joint box [lo, hi]; None when it gives up.

    CONNECT walks the straight edge towards the new node in one batch check and keeps its free prefix, which is
    what repeated EXTEND steps would reach, at one call instead of one per step.
    """
    trees = (_Tree(qa, max_nodes + 64), _Tree(qb, max_nodes + 64))
    a, b = 0, 1
    while trees[0].size + trees[1].size < max_nodes:
        q_rand = rng.uniform(lo, hi)
        ta, tb = trees[a], trees[b]
        i = ta.nearest(q_rand)
        q_new = _steer(ta.nodes[i], q_rand)
        if edges.free(ta.nodes[i], q_new):
            i_new = ta.add(q_new, i)
            j = tb.nearest(q_new)
            reach, whole = edges.free_prefix(tb.nodes[j], q_new)
            if whole:
                path = ta.branch(i_new)[::-1] + tb.branch(j)[::1]
                return path if a == 0 else path[::-1]
            if np.max(np.abs(reach - tb.nodes[j])) > 1e-9:
                tb.add_edge(j, reach)
        a, b = b, a
    return None


def _skip_vertices(edges: EdgeChecker, path: list[np.ndarray]) -> list[np.ndarray]:
    """From each vertex, jump to the farthest later vertex it sees in a straight line."""
    out = [path[0]]
    i = 0
    while i < len(path) - 1:
        j = len(path) - 1
        while j > i + 1 and not edges.free(path[i], path[j]):
            j -= 1
        out.append(path[j])
        i = j
    return out


def _tighten(edges: EdgeChecker, path: list[np.ndarray], rounds: int, steps: int) -> list[np.ndarray]:
    """Pull every via point towards the chord between its neighbours, as far as both its edges stay free.

    The target is the via point's projection on the chord; the largest free fraction of the way there is found by
    bisection (``steps`` halvings). Any point of the chord gives a sum of the two edge lengths no longer than the
    via point's (the sum is convex and equals the chord on it), so no accepted move lengthens the path. Stops
    after ``rounds`` passes or a pass that gains less than TIGHTEN_MIN_GAIN of the length.
    """
    path = list(path)
    for _ in range(rounds):
        before = path_length(np.array(path))
        for i in range(1, len(path) - 1):
            a, v, b = path[i - 1], path[i], path[i + 1]
            ab = b - a
            u = float(np.clip((v - a) @ ab / max(ab @ ab, 1e-15), 0.0, 1.0))
            target = a + u * ab
            lo, hi = 0.0, 1.0
            for _ in range(steps):
                t = (lo + hi) / 2
                q = v + t * (target - v)
                if edges.free(a, q) and edges.free(q, b):
                    lo = t
                else:
                    hi = t
            if lo > 0.0:
                path[i] = v + lo * (target - v)
        if before - path_length(np.array(path)) < TIGHTEN_MIN_GAIN * before:
            break
    return path


def _informed_via(edges: EdgeChecker, path: list[np.ndarray], rng: np.random.Generator, samples: int,
                  lo: np.ndarray, hi: np.ndarray) -> list[np.ndarray]:
    """Single-via paths start -> v -> goal with v drawn in the set where they are shorter than ``path`` (a prolate
    hyperspheroid with the ends as foci, Gammell et al. 2014), within [lo, hi]; the first free one replaces the
    path and the draws go on in the smaller set. Reaches a shorter route the local shortcuts cannot."""
    qa, qb = path[0], path[-1]
    d = qb - qa
    c_min = float(np.linalg.norm(d))
    if c_min < 1e-12 or len(path) < 3:
        return path
    basis, _ = np.linalg.qr(np.column_stack([d / c_min, np.eye(len(d))]))  # first column along the foci
    basis[:, 0] *= np.sign(basis[:, 0] @ d)
    centre = (qa + qb) / 2
    best = path_length(np.array(path))
    for _ in range(samples):
        x = rng.standard_normal(len(d))
        x *= rng.uniform() ** (1 / len(d)) / np.linalg.norm(x)  # uniform in the unit ball
        radii = np.full(len(d), np.sqrt(max(best ** 2 - c_min ** 2, 0.0)) / 2)
        radii[0] = best / 2
        v = centre + basis @ (radii * x)
        if np.any(v < lo) or np.any(v > hi):
            continue
        length = float(np.linalg.norm(v - qa) + np.linalg.norm(qb - v))
        if length >= best or edges.checker.collides(v):
            continue
        # cheapest rejections first: a few coarse configurations of each edge, then the edges
        if edges.quick_hit(qa, v) is None and edges.quick_hit(v, qb) is None and edges.free(qa, v) \
                and edges.free(v, qb):
            path, best = [qa, v, qb], length
    return path


def shortcut(edges: EdgeChecker, path: list[np.ndarray], rng: np.random.Generator, lo: np.ndarray, hi: np.ndarray,
             tries: int | None = None) -> list[np.ndarray]:
    """Vertex skipping, random shortcuts between points on the path, vertex skipping again (every waypoint is a
    stop of the rest-to-rest timing, so this pass also removes the ones the random cuts left behind), single-via
    paths drawn where they would be shorter (within the joint box [lo, hi]), then the via points pulled taut.
    No step lengthens the path; the ends stay where they are."""
    path = _skip_vertices(edges, [np.asarray(q, float) for q in path])
    for _ in range(SHORTCUT_TRIES if tries is None else tries):
        if len(path) < 3:
            break
        seg = np.linalg.norm(np.diff(path, axis=0), axis=1)
        cum = np.concatenate([[0.0], np.cumsum(seg)])
        u, v = np.sort(rng.uniform(0.0, cum[-1], 2))
        ku = min(int(np.searchsorted(cum, u, side="right")) - 1, len(path) - 2)
        kv = min(int(np.searchsorted(cum, v, side="right")) - 1, len(path) - 2)
        if ku == kv:
            continue
        qu = path[ku] + (path[ku + 1] - path[ku]) * ((u - cum[ku]) / max(seg[ku], 1e-15))
        qv = path[kv] + (path[kv + 1] - path[kv]) * ((v - cum[kv]) / max(seg[kv], 1e-15))
        if edges.free(qu, qv):
            path = path[: ku + 1] + [qu, qv] + path[kv + 1:]
    path = _skip_vertices(edges, path)
    path = _informed_via(edges, path, rng, VIA_SAMPLES, lo, hi)
    return _tighten(edges, path, TIGHTEN_ROUNDS, TIGHTEN_STEPS)


@dataclass
class Search:
    """What ``find_path`` did: the edge checks of the lazy search and, if it had to, of the full one."""

    lazy: EdgeChecker
    full: EdgeChecker | None = None  # set when the lazy path failed its full-resolution check


def find_path(world: CollisionWorld, checker: Checker, qa: np.ndarray, qb: np.ndarray, lo: np.ndarray,
              hi: np.ndarray, rng: np.random.Generator, accept: Callable[[list[np.ndarray]], Any] | None = None,
              ) -> tuple[list[np.ndarray] | None, Any, Search]:
    """RRT-Connect + shortcut with lazy edge checks (1 deg only), then the path checked at the full resolution by
    ``accept`` (a result, or None when it collides; default: every edge with ``EdgeChecker.free``). When that
    fails, RRT-Connect + shortcut again with full edge checks, from the generator's state (deterministic).

    Returns (path, what accept returned, Search); path None when RRT-Connect gives up (the lazy search gives up
    only where the full one would: its checks are a subset).
    """
    full, final = EdgeChecker(world, checker), EdgeChecker(world, checker)
    accept = accept or (lambda p: p if all(final.free(a, b) for a, b in zip(p[:-1], p[1:])) else None)
    search = Search(EdgeChecker(world, checker, lazy=True))
    for edges in (search.lazy, full):
        if edges is full:
            search.full = full
        found = rrt_connect(edges, qa, qb, lo, hi, rng)
        if found is None:
            return None, None, search
        path = shortcut(edges, found, rng, lo, hi)
        result = accept(path)
        if result is not None:
            return path, result, search
    return path, None, search


def path_length(path: np.ndarray) -> float:
    path = np.atleast_2d(path)
    return float(np.sum(np.linalg.norm(np.diff(path, axis=0), axis=1))) if len(path) > 1 else 0.0
