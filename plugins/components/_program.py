"""Force-mode motion primitives shared by the built-in actuation programs.

They use only the ``ActuationContext`` and the ``Robot`` protocol, so the same program runs on the simulator and on
the real UR5e. Everything is expressed in the component frame (x along the control's travel, z out of the panel):
``pos`` is the TCP displacement since the program started, ``reaction`` the force the control pushes back with
(the F/T reading, which is the reaction on the tool, projected on the component axes).
"""

from __future__ import annotations

import math
from typing import Any

from arto_exec.robot.protocol import FORCE_MODE_FRAME_AS_GIVEN

DAMPING = 0.005  # the controller default (the real recordings were made with it)
GAIN_SCALING = 1.0
ROT_LIMIT = 0.05  # rad of allowed deviation on non-compliant rotation axes
DEV_LIMIT = 0.005  # m of allowed deviation on non-compliant translation axes
SETTLE_CYCLES = 15  # cycles recorded after force mode stops, while the arm comes to rest


class Program:
    def __init__(self, ctx: Any, *, damping: float = DAMPING, gain_scaling: float = GAIN_SCALING) -> None:
        self.ctx = ctx
        self.robot = ctx.robot
        comp = ctx.component
        self.frame = [float(v) for v in ctx.task_frame]
        R = comp.rotation
        self._axes = tuple(float(v) for v in R.T.reshape(-1))  # rows: x, y, z axes of the component (base frame)
        s = ctx.last if ctx.last is not None else self.robot.state()
        self.s = s
        self.p0 = [float(v) for v in s.tcp_pose[:3]]
        self.q0 = [float(v) for v in s.q]
        self.k = 0
        self._turn_sign = -1.0 if self._tool_z_dot_normal() < 0 else 1.0
        self.robot.force_mode_set_damping(damping)
        self.robot.force_mode_set_gain_scaling(gain_scaling)

    # ---- reading ---------------------------------------------------------------------------------------------
    def pos(self, s: Any = None) -> tuple[float, float, float]:
        s = self.s if s is None else s
        x, y, z, _, _, _ = s.tcp_pose.tolist()
        x0, y0, z0 = self.p0
        dx, dy, dz = x - x0, y - y0, z - z0
        a = self._axes
        return (a[0] * dx + a[1] * dy + a[2] * dz, a[3] * dx + a[4] * dy + a[5] * dz,
                a[6] * dx + a[7] * dy + a[8] * dz)

    def reaction(self, s: Any = None) -> tuple[float, float, float]:
        s = self.s if s is None else s
        fx, fy, fz, _, _, _ = s.tcp_force.tolist()
        a = self._axes
        return (a[0] * fx + a[1] * fy + a[2] * fz, a[3] * fx + a[4] * fy + a[5] * fz,
                a[6] * fx + a[7] * fy + a[8] * fz)

    def reaction_torque_z(self, s: Any = None) -> float:
        s = self.s if s is None else s
        _, _, _, tx, ty, tz = s.tcp_force.tolist()
        a = self._axes
        return a[6] * tx + a[7] * ty + a[8] * tz

    def turned(self, s: Any = None) -> float:
        """Rotation of the tool about the component normal since the start [rad] (positive = counter-clockwise
        about +z). The TCP lies on the wrist-3 axis, pointing into the panel, so it is minus the wrist-3 travel."""
        s = self.s if s is None else s
        return self._turn_sign * (float(s.q[5]) - self.q0[5])

    def _tool_z_dot_normal(self) -> float:
        rx, ry, rz = (float(v) for v in self.s.tcp_pose[3:6])
        th = math.sqrt(rx * rx + ry * ry + rz * rz)
        if th < 1e-12:
            zx, zy, zz = 0.0, 0.0, 1.0
        else:
            kx, ky, kz = rx / th, ry / th, rz / th
            c, sn = math.cos(th), math.sin(th)
            zx, zy, zz = kx * kz * (1 - c) + ky * sn, ky * kz * (1 - c) - kx * sn, c + kz * kz * (1 - c)
        a = self._axes
        return zx * a[6] + zy * a[7] + zz * a[8]

    # ---- commanding ------------------------------------------------------------------------------------------
    def cycle(self, selection, wrench, limits) -> Any:
        """One 500 Hz cycle in force mode (component frame)."""
        self.robot.force_mode(self.frame, selection, wrench, FORCE_MODE_FRAME_AS_GIVEN, limits)
        self.s = self.ctx.cycle()
        self.k += 1
        return self.s

    def hold(self, cycles: int) -> Any:
        """Hold the pose in force mode (no compliant axis) for some cycles."""
        sel, w, lim = (0, 0, 0, 0, 0, 0), [0.0] * 6, [DEV_LIMIT] * 3 + [ROT_LIMIT] * 3
        for _ in range(cycles):
            self.cycle(sel, w, lim)
        return self.s

    def finish(self, settle: int = SETTLE_CYCLES) -> None:
        """Force mode off and a few recorded cycles while the arm comes to rest."""
        self.robot.force_mode_stop()
        for _ in range(settle):
            self.s = self.ctx.cycle()
            self.k += 1

    def note(self, **facts: Any) -> None:
        self.ctx.notes.update(facts)


def limits(speed_xyz=(0.0, 0.0, 0.0), speed_rot=(0.0, 0.0, 0.0), selection=(0, 0, 0, 0, 0, 0)) -> list[float]:
    """Force-mode limits: speed on the compliant axes, allowed deviation on the others."""
    out = []
    for i in range(6):
        if selection[i]:
            out.append(float((speed_xyz + speed_rot)[i]))
        else:
            out.append(DEV_LIMIT if i < 3 else ROT_LIMIT)
    return out


def move_to(prog: Program, targets: dict[int, float], *, force: float = 6.0, gain: float = 4000.0,
            speed: float = 0.02, tol: float = 3e-4, settle: int = 10, timeout_s: float = 1.5,
            hold_axes: tuple[int, ...] = ()) -> bool:
    """Free-space move of the TCP to component-frame coordinates ``{axis: displacement}`` (axes 0-2) with force mode:
    a force proportional to the remaining distance (capped) on each moving axis, the others held. Returns whether
    the target was reached (within ``tol`` for ``settle`` cycles) before the timeout."""
    sel = [0, 0, 0, 0, 0, 0]
    for a in targets:
        sel[a] = 1
    sel_t = tuple(sel)
    lim = limits((speed, speed, speed), selection=sel_t)
    wrench = [0.0] * 6
    inside = 0
    k0 = prog.k
    while (prog.k - k0) * 0.002 < timeout_s:
        pos = prog.pos()
        done = True
        for a, x in targets.items():
            err = x - pos[a]
            if abs(err) > tol:
                done = False
            f = gain * err
            wrench[a] = force if f > force else (-force if f < -force else f)
        inside = inside + 1 if done else 0
        if inside >= settle:
            return True
        prog.cycle(sel_t, wrench, lim)
    return False
