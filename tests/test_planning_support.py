"""Helpers for the planning tests: the demo cockpit made plannable, and an independent dense collision check.

The dense check does not use the planner's collision world or checker: it builds its own Pinocchio geometry from
the robot part list and the cockpit file, interpolates the trajectory every 1 ms (the servo period is 2 ms) and
checks every pair by brute force at the nominal margin.
"""

from __future__ import annotations

import dataclasses
import shutil
from pathlib import Path

import coal
import numpy as np
import pinocchio as pin
import yaml

from arto_exec.planning import Planner
from arto_exec.planning.robot_geometry import add_parts, robot_parts, self_collision_pairs
from arto_exec.planning.ur5e import UR5e
from arto_exec.procedure.load import load_cockpit
from arto_exec.procedure.model import Panel
from repo_paths import COCKPIT, PROCEDURES

# The one change the demo cockpit needs (reported to the lead): A/SKID sat 4 cm above the pedestal levers, so the
# wrist behind the horizontal tool hit the speed brake handle; 15 cm to the right it is clear of the pedestal.
ANTI_SKID_PLANNABLE = [-0.25, 0.69, -0.04]


def plannable_cockpit_dir(tmp: Path) -> Path:
    """A copy of procedures/ (cockpit + demo procedures) in ``tmp`` with the cockpit fix applied."""
    out = tmp / "procedures"
    (out / "cockpits").mkdir(parents=True, exist_ok=True)
    for p in PROCEDURES:
        shutil.copy(p, out / p.name)
    data = yaml.safe_load(COCKPIT.read_text())
    for comp in data["components"]:
        if comp["id"] == "ANTI_SKID":
            comp["position"] = ANTI_SKID_PLANNABLE
    (out / "cockpits" / COCKPIT.name).write_text(yaml.safe_dump(data, sort_keys=False))
    return out


def plannable_cockpit(plugins, tmp: Path):
    """The demo cockpit with the fix, loaded from a copy in ``tmp``."""
    root = plannable_cockpit_dir(tmp)
    return load_cockpit(root / "cockpits" / "a320_single_seat.yaml", plugins.component_types)


def blocked_scene(cockpit, plugins):
    """The FLAP approach from home, and the cockpit with a box across the middle of its straight joint path."""
    free_planner = Planner(cockpit)
    comp = cockpit.components["FLAP"]
    spec = plugins.component_types["flap"].approach(comp, "set", {})
    plan = free_planner.plan_approach(cockpit.home_q, comp, cockpit.initial_states(), spec)
    assert not plan.move.used_planner
    q_mid = (cockpit.home_q + plan.q_pre) / 2
    centre = free_planner.ur.fk(q_mid)[0]
    blocked = dataclasses.replace(cockpit, panels=cockpit.panels + [
        Panel("obstacle", centre, np.array([0.16, 0.16, 0.16]), np.eye(3))])
    return blocked, plan.q_pre


class DenseChecker:
    """Brute-force collision check of every pair at the nominal margin, built from the cockpit independently."""

    def __init__(self, cockpit, states, *, margin: float, target: str | None = None,
                 contact_margin: float = 0.002) -> None:
        self.ur = UR5e(cockpit.tcp_offset_m)
        self.parts = robot_parts(self.ur)
        self.geom = pin.GeometryModel()
        add_parts(self.geom, self.parts)
        bodies = []  # (name, panel of the component or None, centre, rotation, size)
        for p in cockpit.panels:
            bodies.append((p.id, None, p.center, p.rotation, p.size))
        for c in cockpit.components.values():
            if c.body_size is not None:
                centre = c.contact_point(states.get(c.id, c.state)) + c.rotation @ c.body_offset
                bodies.append((c.id, c.panel, centre, c.rotation, c.body_size))
        n = len(self.parts)
        target_panel = next((b[1] for b in bodies if b[0] == target), None)
        margins = np.full((n + len(bodies), n + len(bodies)), margin)
        self.names = [p.name for p in self.parts] + [b[0] for b in bodies]
        for w, (name, _, centre, rot, size) in enumerate(bodies):
            self.geom.addGeometryObject(pin.GeometryObject(name, 0, pin.SE3(rot, np.asarray(centre, float)),
                                                           coal.Box(*size)))
            for i, part in enumerate(self.parts):
                if part.joint == 0 or (part.tool and name == target):
                    continue
                self.geom.addCollisionPair(pin.CollisionPair(i, n + w))
                if part.tool and name == target_panel:
                    margins[i, n + w] = margins[n + w, i] = contact_margin
        for i, j in self_collision_pairs(self.parts):
            self.geom.addCollisionPair(pin.CollisionPair(i, j))
        self.pool = pin.GeometryPool(self.ur.model, self.geom, 1)
        gdata = self.geom.createData()
        gdata.setSecurityMargins(self.geom, margins, True, True)
        self.pool.update(gdata)
        self.gdata = gdata

    def colliding(self, q_samples: np.ndarray, dt: float = 0.002, every: float = 0.001) -> np.ndarray:
        """Times [s] (on the ``every`` grid) at which the linearly interpolated samples collide."""
        q = np.atleast_2d(q_samples)
        t = np.arange(len(q)) * dt
        td = np.arange(0.0, t[-1] + every / 2, every)
        qd = np.column_stack([np.interp(td, t, q[:, k]) for k in range(6)])
        hits = pin.computeCollisionsInParallel(1, self.pool, np.asfortranarray(qd.T), False, False)
        return td[np.asarray(hits, bool)]

    def pairs_at(self, q: np.ndarray) -> list[tuple[str, str]]:
        data = self.ur.model.createData()
        pin.computeCollisions(self.ur.model, data, self.geom, self.gdata, np.asarray(q, float), False)
        out = []
        for k, cp in enumerate(self.geom.collisionPairs):
            if self.gdata.collisionResults[k].isCollision():
                out.append((self.names[cp.first], self.names[cp.second]))
        return out
