"""Collision geometry of the UR5e, the Robotiq Hand-E and the 3D-printed finger tool, as coal shapes on joint frames.

Link shapes are capsules sized from the UR5e drawings (tube radii 45-60 mm, the DH offsets give their positions:
the upper arm runs 138 mm out along the shoulder axis, the forearm 7 mm, the wrist housings sit on their axes).
The end effector is a box for the Hand-E body (86 x 65 mm, 120 mm from the flange with its coupling), a box
enveloping the open fingers and a thin capsule for the finger tool whose tip is the TCP.
"""

from __future__ import annotations

from dataclasses import dataclass

import coal
import numpy as np
import pinocchio as pin

from .ur5e import UR5e

BASE_JOINT = 0  # geometry fixed to the robot base (the universe joint)
FINGER_TOOL_RADIUS_M = 0.005
COVER_SPHERE_MAX_SPAN_M = 0.05  # long parts are covered by several spheres (tighter clearance bounds)


@dataclass(frozen=True)
class Part:
    name: str
    joint: int  # 0 = fixed to the base, 1..6 = moves with that joint
    kind: str  # "capsule" or "box"
    dims: tuple[float, ...]  # capsule: (radius, segment length); box: full sides (x, y, z)
    center: tuple[float, float, float]  # in the joint frame
    axis: str = "z"  # capsule axis in the joint frame
    tool: bool = False  # end effector: may touch the control it actuates

    def shape(self) -> coal.CollisionGeometry:
        if self.kind == "capsule":
            return coal.Capsule(self.dims[0], self.dims[1])
        return coal.Box(*self.dims)

    def rotation(self) -> np.ndarray:
        """Maps the shape's local z (capsule axis) onto ``axis`` of the joint frame."""
        if self.axis == "x":
            return pin.utils.rotate("y", np.pi / 2)
        if self.axis == "y":
            return pin.utils.rotate("x", -np.pi / 2)
        return np.eye(3)

    def key_points(self) -> tuple[np.ndarray, float]:
        """Points (joint frame) whose motion bounds the motion of the whole part, and the radius around them.

        Every point of a box is a convex combination of its corners, every point of a capsule one of its segment
        ends plus at most the radius: a point of the part moves at most as far as the farthest key point plus
        radius times the rotation of the part.
        """
        R = self.rotation()
        if self.kind == "capsule":
            r, length = self.dims
            local = np.array([[0.0, 0.0, -length / 2], [0.0, 0.0, length / 2]])
            radius = r
        else:
            half = np.asarray(self.dims) / 2
            local = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * half
            radius = 0.0
        return local @ R.T + np.asarray(self.center), radius

    def cover_spheres(self) -> tuple[np.ndarray, np.ndarray]:
        """Spheres (centres in the joint frame, radii) whose union contains the part: for clearance lower bounds."""
        R = self.rotation()
        if self.kind == "capsule":
            r, length = self.dims
            k = max(1, int(np.ceil(length / COVER_SPHERE_MAX_SPAN_M)))
            zs = -length / 2 + length * (np.arange(k) + 0.5) / k
            radii = np.full(k, r + length / (2 * k))
        else:
            half = np.asarray(self.dims) / 2
            k = max(1, int(np.ceil(self.dims[2] / COVER_SPHERE_MAX_SPAN_M)))
            zs = -half[2] + 2 * half[2] * (np.arange(k) + 0.5) / k
            radii = np.full(k, float(np.linalg.norm([half[0], half[1], half[2] / k])))
        local = np.column_stack([np.zeros(k), np.zeros(k), zs])
        return local @ R.T + np.asarray(self.center), radii


def robot_parts(model: UR5e) -> list[Part]:
    """Every collision part, base to finger tool. End-effector parts are placed from the model's flange and TCP."""
    flange_z = float(model.model.frames[model.flange_id].placement.translation[2])  # flange along joint-6 z
    tcp = model.tcp_offset_m
    if tcp < 0.16:
        raise ValueError(f"tcp_offset_m {tcp} is shorter than the Hand-E with its fingers (0.16 m)")
    grip_len, finger_end = 0.12, tcp - 0.02
    tool_len = 0.03 - FINGER_TOOL_RADIUS_M  # the capsule's far cap ends exactly at the TCP
    return [
        Part("base", BASE_JOINT, "capsule", (0.075, 0.03), (0.0, 0.0, 0.05)),
        Part("shoulder", 1, "capsule", (0.062, 0.09), (0.0, 0.0, 0.09)),
        Part("shoulder_lift", 2, "capsule", (0.062, 0.12), (0.0, 0.0, 0.05)),
        Part("upper_arm", 2, "capsule", (0.056, 0.425), (-0.2125, 0.0, 0.138), "x"),
        Part("elbow", 3, "capsule", (0.05, 0.12), (0.0, 0.0, 0.07)),
        Part("forearm", 3, "capsule", (0.045, 0.3922), (-0.1961, 0.0, 0.007), "x"),
        Part("wrist1", 4, "capsule", (0.045, 0.09), (0.0, 0.0, 0.045)),
        Part("wrist2", 5, "capsule", (0.045, 0.07), (0.0, 0.0, 0.01)),
        Part("wrist3", 6, "capsule", (0.045, 0.06), (0.0, 0.0, flange_z - 0.045)),
        Part("gripper", 6, "box", (0.086, 0.065, grip_len), (0.0, 0.0, flange_z + grip_len / 2), tool=True),
        Part("fingers", 6, "box", (0.05, 0.022, finger_end - flange_z - grip_len),
             (0.0, 0.0, flange_z + (grip_len + finger_end - flange_z) / 2), tool=True),
        Part("finger_tool", 6, "capsule", (FINGER_TOOL_RADIUS_M, tool_len),
             (0.0, 0.0, flange_z + tcp - FINGER_TOOL_RADIUS_M - tool_len / 2), tool=True),
    ]


# Parts on non-neighbouring joints that are one rigid assembly in the real arm and cannot meet at any angle:
# the shoulder-lift housing sits on the shoulder link above the base, the wrist 1 and wrist 3 housings are held
# apart by the wrist 2 housing between them.
STRUCTURAL_PAIRS = frozenset({frozenset({"base", "shoulder_lift"}), frozenset({"wrist1", "wrist3"})})


def self_collision_pairs(parts: list[Part]) -> list[tuple[int, int]]:
    """Index pairs of parts checked against each other: neither on the same nor on neighbouring joints."""
    pairs = []
    for i, a in enumerate(parts):
        for j in range(i + 1, len(parts)):
            b = parts[j]
            if abs(a.joint - b.joint) <= 1 or frozenset({a.name, b.name}) in STRUCTURAL_PAIRS:
                continue
            pairs.append((i, j))
    return pairs


def add_parts(geom: pin.GeometryModel, parts: list[Part]) -> list[int]:
    ids = []
    for part in parts:
        placement = pin.SE3(part.rotation(), np.asarray(part.center, float))
        obj = pin.GeometryObject(part.name, part.joint, placement, part.shape())
        ids.append(geom.addGeometryObject(obj))
    return ids
