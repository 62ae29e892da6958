"""The collision world of a cockpit (panel boxes, component bodies where their state puts them) and the checks on it.

A configuration collides when any checked pair is closer than the safety margin plus half the checking resolution:
between two checked configurations no point of the robot moves more than the resolution, so the margin itself holds
everywhere along the path, not only at the checked configurations. Checks run in batches through Pinocchio's
broadphase (AABB tree, inflated by the margins) in C++; naming the bodies of a collision and measuring clearance use
the exact coal distances. ``Checker`` holds one set of allowances: on the straight line in to and out of a control
the end effector may touch that control and come to ``contact_margin`` of the panel it is mounted on, and the line
is checked at a finer resolution.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

import coal
import numpy as np
import pinocchio as pin

from ..procedure.model import Cockpit
from .robot_geometry import BASE_JOINT, add_parts, robot_parts, self_collision_pairs
from .ur5e import UR5e

DEFAULT_MARGIN_M = 0.01
DEFAULT_CONTACT_MARGIN_M = 0.002  # end effector to the target's own panel on the entry line
ENVELOPE_POINT_RADIUS_M = 1e-6  # the TCP as a sphere, for the envelope test in the broadphase
ENVELOPE_SLAB_M = 10.0  # thickness of the slabs outside the envelope (the arm reaches 1 m)
CLEARANCE_CHUNK = 8  # configurations per swept box in the clearance bound
FREE_RESOLUTION_M = 0.005  # largest displacement of any robot point between checks, joint-space motion
LINE_RESOLUTION_M = 0.001  # the same on the slow straight lines next to the panel


@dataclass(frozen=True)
class Obstacle:
    name: str
    kind: str  # "panel" or "component"
    center: np.ndarray
    rotation: np.ndarray  # columns = box axes in the base frame
    size: np.ndarray  # full sides
    panel: str | None = None  # the panel a component is mounted on


def cockpit_obstacles(cockpit: Cockpit, states: Mapping[str, Any]) -> list[Obstacle]:
    """Panels, and every component body with a size at the place its current state puts it (levers as they stand)."""
    out = [Obstacle(p.id, "panel", np.asarray(p.center, float), np.asarray(p.rotation, float),
                    np.asarray(p.size, float)) for p in cockpit.panels]
    for c in cockpit.components.values():
        if c.body_size is None:
            continue
        centre = c.contact_point(states.get(c.id, c.state)) + c.rotation @ c.body_offset
        out.append(Obstacle(c.id, "component", centre, c.rotation, np.asarray(c.body_size, float), c.panel))
    return out


@dataclass(frozen=True)
class Clearance:
    distance_m: float  # minimum distance between the robot and the cockpit over the configurations
    index: int  # which configuration
    part: str  # robot part
    body: str  # cockpit body


class CollisionWorld:
    """Robot parts + cockpit boxes in one Pinocchio GeometryModel, with the pairs that are checked."""

    def __init__(self, model: UR5e, obstacles: list[Obstacle], margin: float = DEFAULT_MARGIN_M,
                 contact_margin: float = DEFAULT_CONTACT_MARGIN_M,
                 envelope: tuple[np.ndarray, np.ndarray] | None = None) -> None:
        if margin < 0 or contact_margin < 0:
            raise ValueError("margins must not be negative")
        self.model = model
        # The TCP must stay inside the cockpit workspace box: the supervisor stops the robot when it leaves it.
        self.envelope = None if envelope is None else (np.asarray(envelope[0], float), np.asarray(envelope[1], float))
        self.margin = float(margin)
        self.contact_margin = float(min(contact_margin, margin))
        self.parts = robot_parts(model)
        self.obstacles = list(obstacles)
        self.geom = pin.GeometryModel()
        add_parts(self.geom, self.parts)
        self.n_parts = len(self.parts)
        for ob in self.obstacles:
            obj = pin.GeometryObject(f"cockpit/{ob.name}", 0, pin.SE3(ob.rotation, ob.center), coal.Box(*ob.size))
            self.geom.addGeometryObject(obj)
        self.names = [p.name for p in self.parts] + [ob.name for ob in self.obstacles]
        moving = [i for i, p in enumerate(self.parts) if p.joint != BASE_JOINT]
        # pair index -> (robot part, other geometry); world pairs first, then self pairs
        self.pairs: list[tuple[int, int]] = [(i, self.n_parts + w) for i in moving for w in range(len(self.obstacles))]
        self.pairs += self_collision_pairs(self.parts)
        for a, b in self.pairs:
            self.geom.addCollisionPair(pin.CollisionPair(a, b))
        self.world_pair = np.full((self.n_parts, len(self.obstacles)), -1, dtype=int)
        for k, (a, b) in enumerate(self.pairs):
            if b >= self.n_parts:
                self.world_pair[a, b - self.n_parts] = k
        self.envelope_geoms = self._add_envelope() if self.envelope is not None else []
        self._init_bounds(moving)
        self._checkers: dict[tuple[str | None, bool], Checker] = {}

    def _add_envelope(self) -> list[int]:
        """A point at the TCP and six slabs just outside the envelope, checked against each other at zero margin
        after every other pair: the envelope test runs in the same broadphase call as the collision checks.

        Not in ``pairs`` (these are not bodies of the cockpit); ``outside_envelope`` is the same test in numpy.
        """
        lo, hi = self.envelope
        tcp = self.model.model.frames[self.model.tcp_id]
        point = self.geom.addGeometryObject(pin.GeometryObject("envelope/tcp", tcp.parentJoint, tcp.placement,
                                                               coal.Sphere(ENVELOPE_POINT_RADIUS_M)))
        centre, span = (lo + hi) / 2, (hi - lo) + 2 * ENVELOPE_SLAB_M
        out = [point]
        for axis in range(3):
            for side, face in ((-1, lo[axis]), (1, hi[axis])):
                size = span.copy()
                size[axis] = ENVELOPE_SLAB_M
                c = centre.copy()
                c[axis] = face + side * ENVELOPE_SLAB_M / 2
                g = self.geom.addGeometryObject(pin.GeometryObject(f"envelope/{'-+'[side > 0]}{'xyz'[axis]}", 0,
                                                                   pin.SE3(np.eye(3), c), coal.Box(*size)))
                self.geom.addCollisionPair(pin.CollisionPair(point, g))
                out.append(g)
        return out

    # ---- numpy bounds: key points (how far the robot moves) and cover spheres (how near it comes) ------------------
    def _init_bounds(self, moving: list[int]) -> None:
        centres, radii, joints, owner = [], [], [], []
        points, point_radii, point_joints = [], [], []
        for i in moving:
            part = self.parts[i]
            c, r = part.cover_spheres()
            centres.append(c)
            radii.append(r)
            joints += [part.joint] * len(r)
            owner += [i] * len(r)
            pts, rad = part.key_points()
            points.append(pts)
            point_radii += [rad] * len(pts)
            point_joints += [part.joint] * len(pts)
        self.key_points = np.vstack(points)
        self.key_radii = np.array(point_radii)
        self.key_joint = np.array(point_joints)
        self.sphere_centres = np.vstack(centres)
        self.sphere_radii = np.concatenate(radii)
        self.sphere_joint = np.array(joints)
        self.sphere_starts = np.flatnonzero(np.r_[True, np.diff(owner) != 0])  # first sphere of each part
        self.moving_parts = np.array(moving)
        self._key_groups = _joint_slices(self.key_joint)
        self._sphere_groups = _joint_slices(self.sphere_joint)
        self.box_centres = np.array([ob.center for ob in self.obstacles]).reshape(-1, 3)
        self.box_rot = np.array([ob.rotation for ob in self.obstacles]).reshape(-1, 3, 3)
        self.box_half = np.array([ob.size / 2 for ob in self.obstacles]).reshape(-1, 3)
        extent = np.einsum("wij,wj->wi", np.abs(self.box_rot), self.box_half)  # axis-aligned half extents
        self.box_lo, self.box_hi = self.box_centres - extent, self.box_centres + extent

    def sphere_box_bound(self, X: np.ndarray, radii: np.ndarray, w: int) -> np.ndarray:
        """Lower bound (N,) of the distance between spheres X (N, k, 3) and obstacle ``w``."""
        local = (X - self.box_centres[w]) @ self.box_rot[w]
        outside = np.maximum(np.abs(local) - self.box_half[w], 0.0)
        return (np.linalg.norm(outside, axis=2) - radii).min(axis=1)

    def _positions(self, Q: np.ndarray, local: np.ndarray, groups: list) -> np.ndarray:
        R, t = self.model.joint_rotations_translations(Q)
        X = np.empty((len(R), len(local), 3))
        for j, rows in groups:
            X[:, rows] = (R[:, j] @ local[rows].T).transpose(0, 2, 1) + t[:, j, None]
        return X

    def sphere_positions(self, Q: np.ndarray) -> np.ndarray:
        """World centres (N, S, 3) of the covering spheres of the moving parts."""
        return self._positions(Q, self.sphere_centres, self._sphere_groups)

    def displacement_bound(self, Q: np.ndarray) -> np.ndarray:
        """Upper bound (N-1,) on how far any point of the robot moves between consecutive configurations.

        A point of a part moves at most as far as the farthest of the part's key points plus the key radius times
        the rotation of its link (``Part.key_points``); that rotation is at most the sum of the joint changes up to
        the link.
        """
        Q = np.atleast_2d(Q)
        if len(Q) < 2:
            return np.zeros(0)
        X = self._positions(Q, self.key_points, self._key_groups)
        move = np.linalg.norm(np.diff(X, axis=0), axis=2)
        if self.key_radii.any():
            turn = np.cumsum(np.abs(np.diff(Q, axis=0)), axis=1)[:, self.key_joint - 1]
            move += self.key_radii * turn
        return move.max(axis=1)

    def checker(self, target: str | None = None, *, leaving: bool = False) -> "Checker":
        """The checker for free motion (``target`` None) or for the straight line in to/out of ``target``.

        ``leaving``: the line backs straight out along the normal of ``target``, so the end effector only gains
        distance from that control's panel; it is not checked against it (an actuation may end closer to the panel
        than the contact margin, and the arm must still be able to back out).
        """
        key = (target, leaving and target is not None)
        if key not in self._checkers:
            resolution = FREE_RESOLUTION_M if target is None else LINE_RESOLUTION_M
            self._checkers[key] = Checker(self, target, resolution, leaving=key[1])
        return self._checkers[key]


def _joint_slices(joint_of: np.ndarray) -> list[tuple[int, slice]]:
    """Contiguous rows per joint (parts are listed base to tool, so each joint's rows are one block)."""
    out = []
    for j in range(1, 7):
        rows = np.flatnonzero(joint_of == j)
        if len(rows):
            if np.any(np.diff(rows) != 1):
                raise ValueError("robot parts must be listed in joint order")
            out.append((j, slice(int(rows[0]), int(rows[-1]) + 1)))
    return out


class Checker:
    """Collision checks with one set of allowances, on its own Pinocchio data and broadphase pool."""

    def __init__(self, world: CollisionWorld, target: str | None, resolution_m: float, *,
                 leaving: bool = False) -> None:
        self.world = world
        self.target = target
        self.resolution_m = resolution_m
        self.inflation = resolution_m / 2
        model, geom = world.model.model, world.geom
        self.data = model.createData()
        self.gdata = geom.createData()
        margins = np.full((geom.ngeoms, geom.ngeoms), world.margin + self.inflation)
        self.active = np.ones(len(world.pairs), dtype=bool)
        target_ob = next((ob for ob in world.obstacles if ob.name == target), None)
        if target is not None:
            for w, ob in enumerate(world.obstacles):
                touch = ob.name == target
                near = target_ob is not None and ob.kind == "panel" and ob.name == target_ob.panel
                if not (touch or near):
                    continue
                for i, part in enumerate(world.parts):
                    k = world.world_pair[i, w]
                    if k < 0 or not part.tool:
                        continue
                    if touch or leaving:
                        self.active[k] = False
                        self.gdata.deactivateCollisionPair(int(k))
                    else:
                        g = world.n_parts + w
                        margins[i, g] = margins[g, i] = world.contact_margin + self.inflation
        point, *slabs = world.envelope_geoms or [None]
        for g in slabs:  # the TCP itself against the envelope: no margin, no inflation (ENVELOPE_INSET_M is in it)
            margins[point, g] = margins[g, point] = 0.0
        self.gdata.setSecurityMargins(geom, margins, True, True)
        # placements must be valid before the broadphase builds its tree (fresh data holds uninitialized memory)
        pin.updateGeometryPlacements(model, self.data, geom, self.gdata, pin.neutral(model))
        # one AABB tree per joint subtree: the same results, about 20 % faster here than one tree for all
        self.pool = pin.TreeBroadPhaseManagerPool_DynamicAABBTreeCollisionManager(model, geom, 1)
        self.pool.update(self.gdata)
        lb_mask = np.full(world.world_pair.shape, np.inf)
        for i in range(world.n_parts):
            for w in range(len(world.obstacles)):
                k = world.world_pair[i, w]
                if k >= 0 and self.active[k]:
                    lb_mask[i, w] = 0.0
        self._lb_mask = lb_mask[world.moving_parts]  # (moving parts, obstacles): 0 = checked, inf = skipped

    def first_collision(self, Q: np.ndarray) -> int:
        """Index of the first colliding configuration of Q (N, 6), in the order given, or -1 when all are free."""
        Q = np.atleast_2d(np.asarray(Q, float))
        if len(Q) == 0:
            return -1
        hits = np.asarray(pin.computeCollisionsInParallel(1, self.pool, np.asfortranarray(Q.T), True, True), bool)
        hit = np.flatnonzero(hits)
        return int(hit[0]) if len(hit) else -1

    def outside_envelope(self, Q: np.ndarray) -> np.ndarray:
        """For each configuration of Q (N, 6): is the TCP outside the workspace envelope?"""
        env = self.world.envelope
        if env is None:
            return np.zeros(len(Q), bool)
        p = self.world.model.tcp_positions_batch(Q)
        return np.any((p < env[0]) | (p > env[1]), axis=1)

    def collides(self, q: np.ndarray) -> bool:
        return self.first_collision(np.asarray(q, float)[None]) >= 0

    def collisions_at(self, q: np.ndarray) -> list[tuple[str, str]]:
        """Every (robot part, body) pair closer than its margin at q, closest first (robot parts for self pairs)."""
        world = self.world
        pin.computeCollisions(world.model.model, self.data, world.geom, self.gdata, np.asarray(q, float), False)
        found = []
        for k, (a, b) in enumerate(world.pairs):
            if self.active[k] and self.gdata.collisionResults[k].isCollision():
                d = pin.computeDistance(world.geom, self.gdata, k).min_distance
                found.append((d, world.names[a], world.names[b]))
        out = [(a, b) for _, a, b in sorted(found)]
        if self.outside_envelope(np.asarray(q, float)[None])[0]:
            out.append(("tcp", "the workspace envelope"))
        return out

    def clearance(self, Q: np.ndarray) -> Clearance:
        """Exact minimum distance between the robot and the cockpit over the configurations Q.

        Branch and bound: the configurations are taken in chunks; the axis-aligned box swept by each part over a
        chunk gives a lower bound for every (chunk, part, body), refined by the part's cover spheres per
        configuration; exact coal distances are only computed where a bound is below the best distance found.
        Self-distances are not part of it (they are checked against the margin, not reported).
        """
        world = self.world
        Q = np.atleast_2d(np.asarray(Q, float))
        if len(world.obstacles) == 0 or len(Q) == 0 or not np.isfinite(self._lb_mask).any():
            return Clearance(float("inf"), 0, "", "")
        X = world.sphere_positions(Q)
        r = world.sphere_radii[None, :, None]
        starts = np.arange(0, len(Q), CLEARANCE_CHUNK)
        lo = np.minimum.reduceat(np.minimum.reduceat(X - r, starts, axis=0), world.sphere_starts, axis=1)
        hi = np.maximum.reduceat(np.maximum.reduceat(X + r, starts, axis=0), world.sphere_starts, axis=1)
        gap = np.maximum(np.maximum(world.box_lo[None, None] - hi[:, :, None], lo[:, :, None] - world.box_hi[None, None]),
                         0.0)
        bound = (np.linalg.norm(gap, axis=3) + self._lb_mask[None]).reshape(-1)
        n_parts, n_obs = self._lb_mask.shape
        best = Clearance(float("inf"), 0, "", "")
        placed = -1

        def visit(idx: int) -> None:
            nonlocal best, placed
            c, rest = divmod(idx, n_parts * n_obs)
            p, w = divmod(rest, n_obs)
            rows = slice(starts[c], starts[c] + CLEARANCE_CHUNK)
            spheres = slice(world.sphere_starts[p], world.sphere_starts[p + 1] if p + 1 < n_parts else None)
            fine = world.sphere_box_bound(X[rows, spheres], world.sphere_radii[spheres], w)
            k = int(world.world_pair[world.moving_parts[p], w])
            for n in np.flatnonzero(fine < best.distance_m) + starts[c]:
                if placed != n:
                    pin.updateGeometryPlacements(world.model.model, self.data, world.geom, self.gdata, Q[n])
                    placed = n
                dist = pin.computeDistance(world.geom, self.gdata, k).min_distance
                if dist < best.distance_m:
                    best = Clearance(float(dist), int(n), world.parts[world.moving_parts[p]].name,
                                     world.obstacles[w].name)

        first = int(np.argmin(bound))
        visit(first)
        cand = np.flatnonzero(bound < best.distance_m)
        for idx in cand[np.argsort(bound[cand], kind="stable")]:
            if bound[idx] >= best.distance_m:
                break
            if idx != first:
                visit(int(idx))
        return best
