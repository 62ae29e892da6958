"""A UR5e cell on the fakes: the demo cockpit's AUTOBRAKE_LO button, a station, and the sequencer's step shape.

``run_step`` drives the backend exactly as ``arto_exec.sequencer`` does for one step (approach streamed with
``stream_trajectory``, ``zero_ft_sensor`` at rest, the component's ``actuate(ctx)`` through an ``ActuationContext``
with the supervisor, ``force_mode_stop`` in a ``finally``, the retract streamed, ``stop()`` on any fault). The button
type ships no actuation program yet, so ``press`` is the 500 Hz force-mode press it will run; when
``plugins/components/button.py`` gains ``actuate``, ``actuate_button`` uses it instead.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np

from arto_exec.actuation import ActuationContext
from arto_exec.components import ComponentType
from arto_exec.errors import RobotFault
from arto_exec.motion import stream_trajectory
from arto_exec.plugins import get_plugins
from arto_exec.procedure.load import load_cockpit
from arto_exec.recording import Recorder
from arto_exec.robot.station import Station
from arto_exec.robot.supervisor import Limits, Supervisor
from arto_exec.robot.ur import URRobot

from .rtde import FakeUR

REPO = Path(__file__).resolve().parents[2]
COCKPIT = REPO / "procedures" / "cockpits" / "a320_single_seat.yaml"
HOST = "ur-test.local"
APPROACH_DQ = np.array([0.08, -0.05, 0.06, 0.0, 0.0, 0.04])  # a short, slow joint move near home


def cockpit():
    return load_cockpit(COCKPIT, get_plugins().component_types)


def station(**kw: Any) -> Station:
    base = dict(id="test-cell", host=HOST, tool="Hand-E + finger", tcp_offset=(0.0, 0.0, 0.2, 0.0, 0.0, 0.0),
                payload_kg=1.1, payload_cog_m=(0.0, 0.0, 0.055), speed_factor=0.25, max_force_n=40.0,
                max_torque_nm=3.0, connect_retry_s=2.0)
    base.update(kw)
    return Station(**base)


@dataclass
class Cell:
    robot: URRobot
    fake: FakeUR
    cockpit: Any
    sleeps: list[float] = field(default_factory=list)

    @property
    def button(self):
        return self.cockpit.components["AUTOBRAKE_LO"]

    @property
    def button_type(self) -> ComponentType:
        return get_plugins().component_types["button"]


def make_cell(*, connect: bool = True, keepalive: bool = False, fake_kw: dict | None = None,
              **station_kw: Any) -> Cell:
    cp = cockpit()
    fake = FakeUR(cp.home_q, tcp_offset_m=cp.tcp_offset_m, **(fake_kw or {}))
    sleeps: list[float] = []
    robot = URRobot(HOST, station=station(**station_kw), rtde_factory=fake.factory(), clock=fake.clock,
                    sleep=sleeps.append, keepalive=keepalive)
    cell = Cell(robot, fake, cp, sleeps)
    if connect:
        robot.connect()
    return cell


def smooth_move(q0, dq, n: int = 400) -> np.ndarray:
    """Rest-to-rest cosine profile from q0 to q0 + dq in n samples (peak speed pi/2 * |dq| / (n * 2 ms))."""
    s = 0.5 - 0.5 * np.cos(np.linspace(0.0, np.pi, n))
    return np.asarray(q0, float) + s[:, None] * np.asarray(dq, float)


def free_supervisor(cell: Cell) -> Supervisor:
    cp = cell.cockpit
    return Supervisor(Limits(15.0, 2.0, cp.workspace_min, cp.workspace_max), what="approach")


def actuate_button(ctx: ActuationContext) -> None:
    """The button type's own 500 Hz force-mode program (plugins/components/button.py), unchanged."""
    ctx.ctype.actuate(ctx)


@dataclass
class StepResult:
    recorder: Recorder
    error: RobotFault | None = None
    ctx: ActuationContext | None = None


def run_step(cell: Cell, program: Callable[[ActuationContext], None] = actuate_button,
             max_force_n: float | None = None) -> StepResult:
    """One step the way the sequencer runs it; a RobotFault ends it as ERROR (returned), anything else propagates."""
    robot, comp, ct = cell.robot, cell.button, cell.button_type
    free = free_supervisor(cell)
    recorder = Recorder()
    limits = Limits(max_force_n or comp.max_force_n, comp.max_torque_nm, cell.cockpit.workspace_min,
                    cell.cockpit.workspace_max)
    ctx = None
    try:
        q0 = robot.state().q
        stream_trajectory(robot, smooth_move(q0, APPROACH_DQ), free)
        robot.zero_ft_sensor()
        robot.reset_timing()
        ctx = ActuationContext(robot=robot, component=comp, ctype=ct, action="press", args={}, state=comp.state,
                               approach=ct.approach(comp, "press", {}), supervisor=Supervisor(limits, what=comp.id),
                               recorder=recorder)
        try:
            program(ctx)
        finally:
            robot.force_mode_stop()
        stream_trajectory(robot, smooth_move(robot.state().q, -APPROACH_DQ), free)
    except RobotFault as exc:
        robot.stop()
        return StepResult(recorder, exc, ctx)
    return StepResult(recorder, None, ctx)
