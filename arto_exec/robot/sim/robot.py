"""``SimRobot``: the embedded default robot (``--robot sim``), a simulated UR5e + Hand-E in a simulated cockpit.

It implements ``arto_exec.robot.protocol.Robot`` the way ur_rtde behaves: every ``wait_period`` integrates one
sample interval of physics (arm, force mode, gripper, the mechanisms of the cockpit's components, F/T sensor) and
returns at once. Sim-only extras the sequencer uses when present: ``set_fault`` and ``ground_truth``.
"""

from __future__ import annotations

from math import dist
from typing import Any, Sequence

import numpy as np

from ...errors import RobotFault
from ..protocol import FORCE_MODE_FRAME_AS_GIVEN, SAFETY_NORMAL, SAFETY_REDUCED, RobotState
from .arm import Arm
from .faults import RobotFaultSchedule
from .forcemode import ForceMode
from .mechanism import GRIPPER_FORCE_N, GRIPPER_SPEED_M_S, GRIPPER_STROKE_M, Mechanism, Tool, ToolGeometry
from .sensor import Clock, FTSensor

_ZERO = np.zeros(6)  # no contact (never written to)
_READY_MODES = (SAFETY_NORMAL, SAFETY_REDUCED)
BROAD_PHASE_CYCLES = 10  # how often the set of mechanisms near the tool is recomputed
GRIPPER_SQUEEZE = 0.01  # fraction of the stroke the pads compress past first contact
GRIPPER_MOVE_TIMEOUT_S = 3.0

# Domain randomisation of the robot (each SimRobot draws its own; see docs/simulator.md)
NOISE_SCALE_RANGE = (0.8, 1.25)  # on the fitted F/T noise level
ESTIMATE_GAIN_RANGE = (1.18, 1.38)  # force-mode wrench estimate vs the reported one (real presses: 1.28, 1.29)
ESTIMATE_OFFSET_STD_N = 0.15  # the controller's force view is offset too (sensor accuracy ~4 N, zeroed)


class SimGripper:
    """Hand-E: 0 open .. 1 closed, finite speed; ``move`` blocks (the arm's physics runs meanwhile, unrecorded)."""

    def __init__(self, robot: "SimRobot") -> None:
        self._robot = robot
        self.pos = 0.0
        self.target = 0.0
        self.speed = 1.0
        self.force = 0.5
        self.obj = False
        self.active = False
        self.blocked_at: float | None = None
        self._blocked_width: float | None = None  # width of the part the fingers closed on

    # ---- protocol ----
    def activate(self) -> None:
        self.active = True

    def move(self, position: float, speed: float = 1.0, force: float = 0.5) -> None:
        for name, v in (("position", position), ("speed", speed), ("force", force)):
            if not 0.0 <= float(v) <= 1.0:
                raise ValueError(f"Hand-E {name} must be within 0..1, got {v!r}")
        if not self.active:
            raise RobotFault("simulated Hand-E is not activated: call activate() first", code="gripper")
        self.target, self.speed, self.force = float(position), float(speed), float(force)
        self._robot._run_unrecorded(lambda: not self.moving(), GRIPPER_MOVE_TIMEOUT_S)

    def position(self) -> float:
        return self.pos

    def object_detected(self) -> bool:
        return self.obj

    # ---- physics ----
    def moving(self) -> bool:
        closing_on_part = self.blocked_at is not None and self.target > self.pos
        return abs(self.target - self.pos) > 1e-9 and not closing_on_part

    def grip_force(self) -> float:
        if self.blocked_at is not None and self.target > self.pos - 1e-9:
            return GRIPPER_FORCE_N[0] + self.force * (GRIPPER_FORCE_N[1] - GRIPPER_FORCE_N[0])
        return 0.0

    def advance(self, dt: float, width: float | None) -> None:
        if self.target == self.pos and (self.blocked_at is None or width is not None):
            return
        if self.blocked_at is not None and width == self._blocked_width and self.target > self.pos:
            return  # closed on the same part: the fingers stay where it stopped them
        rate = (GRIPPER_SPEED_M_S[0] + self.speed * (GRIPPER_SPEED_M_S[1] - GRIPPER_SPEED_M_S[0])) / GRIPPER_STROKE_M
        if self.target > self.pos:
            new = min(self.target, self.pos + rate * dt)
            if width is not None:
                g_obj = 1.0 - width / GRIPPER_STROKE_M + GRIPPER_SQUEEZE
                if new >= g_obj:
                    new = max(self.pos, g_obj)
                    self.blocked_at = new
                    self._blocked_width = width
                    self.obj = True
            self.pos = new
        else:
            self.blocked_at = None
            self.obj = False
            self.pos = max(self.target, self.pos - rate * dt)
        if self.blocked_at is not None and width is None:  # the part left the fingers
            self.blocked_at = None
            self.obj = False

    def release_now(self) -> None:
        """Fault: the fingers open (lost grip), without a command."""
        self.target = 0.0
        self.blocked_at = None
        self.obj = False


class SimRobot:
    """A simulated UR5e with a Hand-E, in a cockpit whose components are simulated mechanisms."""

    backend = "sim"

    def __init__(self, components: Sequence[Any], home_q: Sequence[float], *, seed: int | None = None,
                 rng: np.random.Generator | None = None, tcp_offset_m: float = 0.20,
                 tool: ToolGeometry | None = None, randomize: bool = True) -> None:
        from ...plugins import get_plugins

        self.seed = seed
        ss = np.random.SeedSequence(seed) if rng is None else np.random.SeedSequence(int(rng.integers(2**63)))
        s_robot, s_sensor, s_clock, s_mech, s_fault = ss.spawn(5)
        r = np.random.default_rng(s_robot)
        self._fault_rng = np.random.default_rng(s_fault)
        self.arm = Arm(home_q, tcp_offset_m)
        self.sensor = FTSensor(np.random.default_rng(s_sensor),
                               noise_scale=float(r.uniform(*NOISE_SCALE_RANGE)) if randomize else 1.0,
                               crosstalk=randomize)
        self.clock = Clock(np.random.default_rng(s_clock))
        self.fm = ForceMode(r, estimate_gain=float(r.uniform(*ESTIMATE_GAIN_RANGE)) if randomize else 1.0,
                            estimate_offset=np.concatenate([r.normal(0.0, ESTIMATE_OFFSET_STD_N, 3), np.zeros(3)])
                            if randomize else None)
        self.gripper = SimGripper(self)
        self.tool = Tool(tool)
        types = get_plugins().component_types
        self.components = {c.id: c for c in components}
        self.mechanisms: dict[str, Mechanism] = {}
        for c, s in zip(components, s_mech.spawn(len(components))):
            self.mechanisms[c.id] = types[c.type].mechanism(c, np.random.default_rng(s), None)
        self._origins = [tuple(float(v) for v in m.o) for m in self.mechanisms.values()]
        self._reach = [float(m.reach_m) for m in self.mechanisms.values()]
        self._mech_list = list(self.mechanisms.values())
        self._near: list[Mechanism] = []
        self._broad_age = BROAD_PHASE_CYCLES
        self.t = 0.0
        self.mode = "idle"  # idle | servo | force
        self._servo = (self.arm.q.copy(), 0.1, 300.0)
        self.safety_mode = SAFETY_NORMAL
        self.connected = True
        self.program_running = True
        self.payload = (0.0, (0.0, 0.0, 0.0))
        self.robot_fault: RobotFaultSchedule | None = None
        self._w_true = _ZERO
        self._state: RobotState | None = None
        self._pose = self.arm.pose_array()
        self._reported = self.sensor.read_array(self._w_true, 0.002)
        self.cycles = 0
        self._dts: list[float] = []

    # ---- connection ------------------------------------------------------------------------------------------
    def connect(self) -> None:
        return None

    def close(self) -> None:
        self.fm.stop()
        self.mode = "idle"

    def info(self) -> dict[str, Any]:
        return {"backend": "sim", "model": "UR5e (simulated)", "gripper": "Hand-E (simulated)", "seed": self.seed,
                "sensor": self.sensor.describe(), "force_mode": self.fm.describe(),
                "sample_interval_median_s": self.clock.median_s}

    # ---- the 500 Hz cycle ------------------------------------------------------------------------------------
    def init_period(self) -> float:
        return self.t

    def wait_period(self, t_start: Any) -> None:
        self._advance()

    def state(self) -> RobotState:
        s = self._state
        if s is None:
            # the arm replaces (never mutates) its q and qd arrays, and pose and wrench are new arrays each cycle,
            # so the state can hold them as they are
            s = self._state = RobotState(self.t, self.arm.q, self.arm.qd, self._pose, self._reported,
                                         self.safety_mode, self.program_running, self.connected, self.gripper.pos)
        return s

    def reset_timing(self) -> None:
        self._dts = []

    def timing_stats(self) -> dict[str, Any]:
        """Loop statistics in the shape the ur backend reports (the sample intervals of the simulated host)."""
        d = np.asarray(self._dts)
        f = (lambda fn: float(fn(d)) if len(d) else None)
        return {"period_target_s": 0.002, "cycles": len(d), "period_mean_s": f(np.mean), "period_std_s": f(np.std),
                "period_min_s": f(np.min), "period_max_s": f(np.max), "simulated": True}

    def _advance(self) -> None:
        dt, repeat = self.clock.next()
        self._dts.append(dt)
        t = self.t = self.t + dt
        self.cycles += 1
        arm = self.arm
        mode = self.mode
        if mode == "force":
            arm.force_cycle(self.fm, self._w_true, dt)
            if self.robot_fault is not None:
                self.robot_fault.tick(self)
        elif mode == "servo":
            q, la, gain = self._servo
            arm.step_servo(q, la, gain, dt)
        else:
            arm.step_stop(dt)
        tool = self.tool
        tool.p, tool.R, tool.dt, tool.t = arm.pl, arm.Rl, dt, t
        self._broad_age += 1
        near = self._nearby() if self._broad_age >= BROAD_PHASE_CYCLES else self._near
        gripper = self.gripper
        if gripper.target != gripper.pos or gripper.blocked_at is not None:
            width = None
            for m in near:
                width = m.grip_width(tool)
                if width is not None:
                    break
            gripper.advance(dt, width)
            tool.grip_force = gripper.grip_force()
            tool.gripper = gripper.pos
        w = None
        for m in near:
            wm = m.step(tool)
            if wm is not None:
                w = wm if w is None else [a + b for a, b in zip(w, wm)]
            if m.conditions and m.conditions.get("gripper_opens"):
                m.conditions["gripper_opens"] = False
                gripper.release_now()
        # a new array each cycle: force mode reads it next cycle, the sensor now
        w = self._w_true = _ZERO if w is None else np.array(w, dtype=float)
        if repeat and self._state is not None:
            s = self._state
            self._state = RobotState(t, s.q, s.qd, s.tcp_pose, s.tcp_force, self.safety_mode, self.program_running,
                                     self.connected, gripper.pos)
            return
        self._reported = self.sensor.read_array(w, dt)
        self._pose = arm.pose_array()
        self._state = None

    def _nearby(self) -> list[Mechanism]:
        """The mechanisms the tool may touch (recomputed every ``BROAD_PHASE_CYCLES``)."""
        self._broad_age = 0
        p = self.arm.pl
        self._near = [m for m, o, r in zip(self._mech_list, self._origins, self._reach) if m.awake or dist(o, p) < r]
        return self._near

    def _run_unrecorded(self, done, timeout_s: float) -> None:
        """Let time pass (a blocking gripper move): physics runs, nobody records."""
        t_end = self.t + timeout_s
        while not done():
            if self.t > t_end:
                raise RobotFault("simulated Hand-E did not finish its move", code="gripper")
            self._advance()

    # ---- commands --------------------------------------------------------------------------------------------
    def servo_j(self, q: Sequence[float], lookahead_time: float = 0.1, gain: float = 300.0) -> None:
        if not 0.03 <= lookahead_time <= 0.2 or not 100.0 <= gain <= 2000.0:
            raise ValueError(f"servoJ lookahead {lookahead_time} (0.03-0.2) or gain {gain} (100-2000) out of range")
        if self._halted():
            return
        if self.mode == "force":
            self.fm.stop()
        self.mode = "servo"
        self._servo = (np.array(q, dtype=float), float(lookahead_time), float(gain))

    def servo_stop(self) -> None:
        if self.mode == "servo":
            self.mode = "idle"

    def force_mode_set_damping(self, damping: float) -> None:
        if not 0.0 <= damping <= 1.0:
            raise ValueError(f"force-mode damping {damping} outside 0..1")
        self.fm.damping = float(damping)

    def force_mode_set_gain_scaling(self, scaling: float) -> None:
        if not 0.0 <= scaling <= 2.0:
            raise ValueError(f"force-mode gain scaling {scaling} outside 0..2")
        self.fm.gain_scaling = float(scaling)

    def force_mode(self, task_frame: Sequence[float], selection: Sequence[int], wrench: Sequence[float],
                   frame_type: int, limits: Sequence[float]) -> None:
        if frame_type != FORCE_MODE_FRAME_AS_GIVEN:
            raise ValueError(f"the simulator models force-mode type {FORCE_MODE_FRAME_AS_GIVEN} (frame as given) only")
        if not (self.connected and self.program_running and self.safety_mode in _READY_MODES):  # _halted(), inline
            return
        self.fm.command(task_frame, selection, wrench, limits)
        self.mode = "force"

    def force_mode_stop(self) -> None:
        self.fm.stop()
        if self.mode == "force":
            self.mode = "idle"

    def zero_ft_sensor(self) -> None:
        self.sensor.zero_now(self._w_true)
        self._reported = self.sensor.read_array(self._w_true, 0.002)
        self._state = None
        for m in self._mech_list:
            m.begin_action()

    def set_payload(self, mass: float, cog: Sequence[float]) -> None:
        self.payload = (float(mass), tuple(float(c) for c in cog))

    # ---- safety ----------------------------------------------------------------------------------------------
    def stop(self) -> None:
        try:
            self.fm.stop()
            self.mode = "idle"
        except Exception:  # noqa: BLE001 - stop never raises
            pass

    def halt(self) -> None:
        """The controller stops on its own (protective stop, lost link): force mode off, the arm decelerates."""
        self.fm.stop()
        self.mode = "idle"

    def ready(self) -> bool:
        return self.connected and self.program_running and self.safety_mode in _READY_MODES

    def _halted(self) -> bool:
        return not self.ready()

    # ---- sim-only extras ---------------------------------------------------------------------------------------
    def set_fault(self, component_id: str, fault_name: str | None, *, action: str | None = None,
                  args: dict | None = None, state: Any = None) -> None:
        """Impose a fault of the component's catalog (or a robot-level one) for the coming action; None clears.

        ``action``/``args``/``state`` (optional) size faults that depend on the command (e.g. how far an overshoot
        goes); without them the mechanism assumes the component's declared defaults.
        """
        from ...components import ROBOT_FAULTS

        comp = self.components[component_id]
        mech = self.mechanisms[component_id]
        context = {"action": action, "args": dict(args or {}), "state": comp.state if state is None else state}
        if fault_name is None:
            mech.clear_fault()
            self.fm.force_cap = None
            self.robot_fault = None
            return
        if fault_name in ROBOT_FAULTS:
            self.robot_fault = RobotFaultSchedule(fault_name, self._fault_rng, comp)
            return
        mech._clear_pending = False
        mech.restore()
        mech.set_fault(fault_name, self._fault_rng, context)
        cond = mech.conditions
        self.fm.force_cap = cond.get("force_cap_n")

    def recover(self) -> None:
        """Clear a fired robot-level fault (what unlocking a protective stop / reconnecting does on the real one)."""
        self.robot_fault = None
        self.safety_mode = SAFETY_NORMAL
        self.connected = True
        self.sensor.saturate_channel = None
        self.sensor.nan = False

    def ground_truth(self, component_id: str, action: str, args: dict, state_before: Any) -> dict[str, Any]:
        """What the last action did to the component, from the simulated mechanism (never from the fault name)."""
        from ...plugins import get_plugins

        mech = self.mechanisms[component_id]
        ct = get_plugins().component_types[self.components[component_id].type]
        label = int(mech.label(action, dict(args or {}), state_before))
        return {"label": label, "label_meaning": ct.classes.get(label, f"class {label}"),
                "final_state": mech.state(), "fault": mech.fault,
                "robot_fault": self.robot_fault.describe() if self.robot_fault else None,
                "mechanism": mech.describe()}


def make_sim(url: str = "sim", *, cockpit: Any, seed: int | None = None, faults: Any = None,
             station: Any = None) -> SimRobot:
    """Factory for ``--robot sim``: the cockpit's components as mechanisms, the arm at ``cockpit.home_q``.

    ``faults``: optional mapping component id -> fault name (or "ID=fault" strings) imposed from the start.
    ``station``: optional ``arto_exec.robot.station.Station``; its force-mode damping and gain scaling become the
    controller's initial settings.
    """
    robot = SimRobot(list(cockpit.components.values()), cockpit.home_q, seed=seed,
                     tcp_offset_m=float(cockpit.tcp_offset_m))
    if station is not None:
        for attr, setter in (("force_damping", robot.force_mode_set_damping),
                             ("force_gain_scaling", robot.force_mode_set_gain_scaling)):
            v = getattr(station, attr, None)
            if v is not None:
                setter(float(v))
    for cid, name in _fault_items(faults):
        if cid not in robot.components:
            raise ValueError(f"fault for unknown component {cid!r}")
        robot.set_fault(cid, name)
    return robot


def _fault_items(faults: Any) -> list[tuple[str, str]]:
    if not faults:
        return []
    if isinstance(faults, dict):
        return [(str(k), str(v)) for k, v in faults.items()]
    out = []
    for item in faults:
        if isinstance(item, str):
            cid, _, name = item.partition("=")
            out.append((cid.strip(), name.strip()))
        else:
            cid, name = item
            out.append((str(cid), str(name)))
    return out

