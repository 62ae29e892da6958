"""What a component-type plugin's ``mechanism(component, rng, fault)`` returns: a simulated control.

A mechanism lives in its component's frame (origin ``component.position``, +z out of the panel). Each 2 ms step the
simulator hands it the tool (TCP pose, gripper) and gets back the wrench the control exerts on the tool, which the
F/T sensor then reports. Internal degrees of freedom (plunger depth, bat angle, knob angle, lever lift and travel)
are quasi-static: massless, damped, advanced with a linearly implicit step so stiff contacts stay stable at 2 ms.

Faults are physical conditions of the mechanism (a jammed plunger, a stiff spring, an obstruction in the gate), or
conditions of the robot the mechanism asks for in ``conditions`` (e.g. ``force_cap_n``: the controller delivers less
force than commanded). The class a recording gets is what the mechanism ended up doing (``label``), never the
fault's declared class.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

GRIPPER_STROKE_M = 0.050  # Hand-E: 50 mm total stroke
GRIPPER_FORCE_N = (20.0, 185.0)  # Hand-E grip force at force fraction 0 and 1
GRIPPER_SPEED_M_S = (0.020, 0.150)  # Hand-E finger speed at speed fraction 0 and 1


@dataclass
class ToolGeometry:
    """The tool as the mechanisms see it. Finger: a flat-ended cylinder on the TCP axis (3D-printed finger tool)."""

    finger_radius_m: float = 0.005
    # rubber pads (shear modulus ~1 MPa, ~2 cm^2, ~2 mm thick: ~1e5 N/m each) in series with the printed fingertips
    # and the arm's own joint compliance: ~1e4 N/m at the TCP
    pad_stiffness_n_m: float = 1.2e4  # translational stiffness of the grasp (both pads)
    pad_torsion_nm_rad: float = 10.0  # torsional stiffness about the tool axis on a ~25 mm knob
    pad_friction: float = 0.9  # rubber on plastic/metal
    # across the fingers an off-centre part is pressed by one pad first: the printed fingertips bend (real knob
    # clamps show 2-3 N, KNOB/ECAM__KNOB_CLAMPthenZERO_REAL_OPEN163_-2N_800_n127.csv)
    centring_stiffness_n_m: float = 5e3


class Tool:
    """The tool state the robot hands to the mechanisms each step (one instance, updated in place)."""

    __slots__ = ("p", "R", "grip_force", "gripper", "geometry", "dt", "t")

    def __init__(self, geometry: ToolGeometry | None = None) -> None:
        self.p = (0.0, 0.0, 0.0)  # TCP position, base frame (floats)
        self.R = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)  # TCP orientation, base frame, row-major floats
        self.grip_force = 0.0  # normal force of the pads on a grasped object [N] (0: nothing held)
        self.gripper = 0.0  # 0 open .. 1 closed
        self.geometry = geometry or ToolGeometry()
        self.dt = 0.002
        self.t = 0.0


class Mechanism:
    """Base class: frame bookkeeping, conversion of local forces to the wrench on the tool, action trackers."""

    reach_m = 0.08  # the tool can touch the control only when the TCP is this close to its origin

    def __init__(self, component: Any, rng: np.random.Generator, fault: str | None = None) -> None:
        self.component = component
        self.rng = rng
        self.o = np.asarray(component.position, float).copy()
        self.Rc = np.asarray(component.rotation, float).copy()
        self._ox, self._oy, self._oz = self.o.tolist()
        self._Rc = tuple(self.Rc.reshape(-1).tolist())  # row-major
        self.fault: str | None = None
        self.conditions: dict[str, Any] = {}  # robot-side conditions this mechanism's fault asks for
        self.drawn: dict[str, Any] = {}  # hidden parameters drawn for this mechanism (for the metadata)
        self.awake = False  # True while the mechanism moves on its own (a lever springing back)
        self.in_contact = False
        self._clear_pending = False

    # ---- frames ----------------------------------------------------------------------------------------------
    def local(self, p: tuple) -> tuple[float, float, float]:
        """TCP position (3 floats, base frame) in the component frame: Rc^T (p - o)."""
        R = self._Rc
        px, py, pz = p
        dx, dy, dz = px - self._ox, py - self._oy, pz - self._oz
        return (R[0] * dx + R[3] * dy + R[6] * dz, R[1] * dx + R[4] * dy + R[7] * dz,
                R[2] * dx + R[5] * dy + R[8] * dz)

    def wrench(self, fx: float, fy: float, fz: float, rx: float = 0.0, ry: float = 0.0, rz: float = 0.0,
               tz: float = 0.0) -> list[float]:
        """Wrench on the tool at the TCP, base frame, from a local force applied at local offset r from the TCP
        plus a local torque ``tz`` about the component normal."""
        lx = ry * fz - rz * fy
        ly = rz * fx - rx * fz
        lz = rx * fy - ry * fx + tz
        R = self._Rc
        return [R[0] * fx + R[1] * fy + R[2] * fz, R[3] * fx + R[4] * fy + R[5] * fz,
                R[6] * fx + R[7] * fy + R[8] * fz, R[0] * lx + R[1] * ly + R[2] * lz,
                R[3] * lx + R[4] * ly + R[5] * lz, R[6] * lx + R[7] * ly + R[8] * lz]

    def tool_angle(self, R: tuple) -> float:
        """Rotation of the tool about the component normal: angle of the TCP x axis in the component x-y plane."""
        xb0, xb1, xb2 = R[0], R[3], R[6]
        Rc = self._Rc
        cx = Rc[0] * xb0 + Rc[3] * xb1 + Rc[6] * xb2
        cy = Rc[1] * xb0 + Rc[4] * xb1 + Rc[7] * xb2
        return math.atan2(cy, cx)

    # ---- the interface the simulator calls -------------------------------------------------------------------
    def step(self, tool: Tool) -> list[float] | None:
        """Advance one step with the tool where it is; return the wrench on the tool (base frame) or None."""
        raise NotImplementedError

    def grip_width(self, tool: Tool) -> float | None:
        """Width of the part between the gripper fingers at the tool's pose, or None (nothing to grasp there)."""
        return None

    def state(self) -> Any:
        """The component state (as the cockpit file names it) the mechanism is in now; None between states."""
        raise NotImplementedError

    def begin_action(self) -> None:
        """A new action starts (the F/T sensor is zeroed): a cleared fault's physics go back to nominal now, and
        the trackers the coming label is computed from restart."""
        if self._clear_pending:
            self._clear_pending = False
            self.fault = None
            self.restore()
        self.reset_trackers()

    def reset_trackers(self) -> None:
        """Restart what ``label`` looks at (the state before, extremes reached)."""

    def restore(self) -> None:
        """Nominal physics again, keeping where the control physically is."""

    def label(self, action: str, args: dict, state_before: Any) -> int:
        """The class the last action ended in, from the simulated physics."""
        raise NotImplementedError

    def set_fault(self, name: str, rng: np.random.Generator, context: dict | None = None) -> None:
        """Impose a catalog fault. ``context``: action, args, state of the coming step, if known."""
        raise ValueError(f"{type(self).__name__} has no fault {name!r}")

    def clear_fault(self) -> None:
        """The fault is over: robot-side conditions end now; the mechanism's own condition stays until the next
        action begins, so what the faulted action did (and its label) is left as it was."""
        self.conditions = {}
        if self.fault is not None:
            self._clear_pending = True

    def describe(self) -> dict[str, Any]:
        return {"fault": self.fault, **self.drawn}


def implicit_step(x: float, f_drive: float, k_drive: float, f_resist: float, k_resist: float, damping: float,
                  dt: float, friction: float = 0.0) -> float:
    """One linearly implicit step of a massless damped DOF: damping * dx/dt = f_drive(x) - f_resist(x) - friction.

    ``k_drive`` = -d f_drive/dx, ``k_resist`` = d f_resist/dx (clamped at 0 for stability). Coulomb friction holds
    the DOF while the net force is below it.
    """
    net = f_drive - f_resist
    if friction > 0.0:
        if abs(net) <= friction:
            return x
        net -= math.copysign(friction, net)
    return x + dt * net / (damping + dt * (k_drive + max(k_resist, 0.0)))


class PadGrip:
    """The rubber-pad grasp: a compliant, friction-limited coupling between the tool and a handle point.

    ``anchor`` is where, relative to the tool, the handle sits in the pads; when the pad force exceeds the friction
    limit the handle slips and the anchor moves so the force stays at the limit.
    """

    def __init__(self) -> None:
        self.engaged = False
        self.anchor = [0.0, 0.0, 0.0]  # handle minus tool, component frame, when unloaded
        self.angle_anchor = 0.0  # handle angle minus tool angle about the normal
        self.slipped = 0.0  # total slip [m] (diagnostics)

    def update(self, tool: Tool, tool_local: tuple, handle: tuple, tool_angle: float = 0.0,
               handle_angle: float = 0.0, between: bool = True) -> bool:
        """Engage (on closing, if this part is the one between the fingers) or release (on opening); returns
        whether the handle is held."""
        if tool.grip_force > 0.0:
            if not self.engaged:
                if not between:
                    return False
                self.engaged = True
                self.anchor = [h - t for h, t in zip(handle, tool_local)]
                self.anchor[1] = 0.0  # the fingers close along the component y axis and centre the part
                self.angle_anchor = handle_angle - tool_angle
        else:
            self.engaged = False
        return self.engaged

    def force_limit(self, tool: Tool) -> float:
        g = tool.geometry
        return 2.0 * g.pad_friction * tool.grip_force

    def torque_limit(self, tool: Tool, radius: float) -> float:
        g = tool.geometry
        return 2.0 * g.pad_friction * tool.grip_force * radius

    @staticmethod
    def stiffness(tool: Tool) -> tuple[float, float, float]:
        """Per component axis: shear of the pads along x and z, the fingers' bending across them (y)."""
        g = tool.geometry
        return g.pad_stiffness_n_m, g.centring_stiffness_n_m, g.pad_stiffness_n_m

    def target(self, tool_local: tuple) -> tuple[float, float, float]:
        """Where the pads pull the handle to (unloaded handle position)."""
        a = self.anchor
        return (tool_local[0] + a[0], tool_local[1] + a[1], tool_local[2] + a[2])

    def limit(self, tool: Tool, force: list[float], tool_local: tuple, handle: tuple) -> list[float]:
        """Clip the pad force at the friction limit, moving the anchor (slip)."""
        fmax = self.force_limit(tool)
        f0, f1, f2 = force
        n = math.sqrt(f0 * f0 + f1 * f1 + f2 * f2)
        if n > fmax:
            s = fmax / n
            k = self.stiffness(tool)
            force = [f * s for f in force]
            # the anchor moves so the spring force equals the clipped force
            for i in range(3):
                new = handle[i] - tool_local[i] + force[i] / k[i]
                self.slipped += abs(new - self.anchor[i])
                self.anchor[i] = new
        return force
