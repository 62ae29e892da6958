"""Fakes of ur_rtde 1.6.5's ``RTDEControlInterface``, ``RTDEReceiveInterface`` and ``DashboardClient``.

Same method names and the same positional signatures as the bindings (``arg0``-style parameters are positional-only
here, as pybind11 makes them; ``tests/test_ur_fakes.py`` checks every signature against the installed ur_rtde), the
same argument type rules (a float where pybind11 wants an int is a TypeError) and the same behaviour where it
matters to a caller: constructors raise ``RuntimeError`` when the robot does not answer, ``servoJ`` rejects a
lookahead or gain out of range with ``ValueError``, commands return ``False`` when the control script is not
running (protective stop, watchdog), a dropped link makes getters return stale values with ``isConnected()`` false
and a command try to reconnect (recorded, then ``RuntimeError``), the watchdog stops the script when no command
arrives for ``1/min_frequency`` s, and the dashboard refuses to unlock a protective stop within 5 s.

One ``FakeUR`` is the robot cell the three interfaces share: a UR5e (the real Pinocchio model of
``arto_exec.planning.ur5e``) that tracks servo targets one period late, a force mode that drives the TCP along the
task frame's z against a spring contact ``contact_gap_m`` beyond where force mode started, an F/T sensor with bias
(removed by ``zeroFtSensor``) and seeded noise, and a virtual clock in integer microseconds that advances 2 ms per
``waitPeriod`` (so tests are fast and deterministic). Every call is logged in ``calls``.
"""

from __future__ import annotations

from datetime import timedelta
from typing import Any

import numpy as np

from arto_exec.planning.ur5e import UR5e
from arto_exec.robot.ur import RTDEFactory
from arto_exec.transforms import rotvec_to_matrix

PERIOD_US = 2000
DT = PERIOD_US * 1e-6
START_TICK = 512_345  # the controller has been running a while: timestamps do not start at 0
ADMITTANCE = 0.01  # m/s per N of wrench error along the compliant axis
SERIAL = "20235500001"
POLYSCOPE = "URSoftware 5.15.0.120543 (Jan 17 2024)"

# Control-interface methods that do not command the robot (local timing and cached state).
QUERIES = {"initPeriod", "waitPeriod", "isConnected", "isProgramRunning", "isSteady", "getRobotStatus",
           "disconnect"}


def _seq(name: str, v: Any, n: int | None = None, *, ints: bool = False) -> list:
    if isinstance(v, (str, bytes)) or not hasattr(v, "__len__"):
        raise TypeError(f"{name}(): incompatible function arguments: expected a list, got {type(v).__name__}")
    out = [_int(name, x) if ints else _float(name, x) for x in v]
    if n is not None and len(out) != n:
        raise ValueError(f"{name}(): expected {n} values, got {len(out)}")  # ur_rtde would send garbage registers
    return out


def _float(name: str, x: Any) -> float:
    if isinstance(x, (str, bytes)) or x is None or not isinstance(x, (int, float, np.integer, np.floating)):
        raise TypeError(f"{name}(): incompatible function arguments: {x!r} is not a float")
    return float(x)


def _int(name: str, x: Any) -> int:
    # pybind11's int caster refuses Python floats (and numpy floats) outright.
    if isinstance(x, (float, np.floating)) or not isinstance(x, (int, np.integer)):
        raise TypeError(f"{name}(): incompatible function arguments: {x!r} is not an int")
    return int(x)


def _within(name: str, v: float, lo: float, hi: float) -> None:
    if np.isnan(v):
        raise ValueError("The value is considered NaN")
    if not lo <= v <= hi:
        raise ValueError(f"The value is not within [{lo:g};{hi:g}]")


class FakeUR:
    def __init__(self, q0, *, tcp_offset_m: float = 0.20, seed: int = 0, refuse_receive: int = 0,
                 refuse_control: int = 0, dashboard_up: bool = True, serial: str = SERIAL, model: str = "UR5",
                 version: str = POLYSCOPE, contact_gap_m: float = 0.004, stiffness: float = 20000.0,
                 noise_n: float = 0.05, bias=(1.2, -0.7, 2.5, 0.04, -0.02, 0.01), safety_mode: int = 1,
                 command_us: int = 20) -> None:
        self.model = UR5e(tcp_offset_m)
        self.q = np.array(q0, float)
        self.qd = np.zeros(6)
        self.rng = np.random.default_rng(seed)
        self.refuse = {"receive": refuse_receive, "control": refuse_control}
        self.attempts = {"receive": 0, "control": 0, "dashboard": 0}
        self.dashboard_up = dashboard_up
        self.serial, self.robot_model, self.version = serial, model, version
        self.contact_gap_m, self.stiffness, self.noise_n = contact_gap_m, stiffness, noise_n
        self.bias = np.array(bias, float)
        self.offset = np.zeros(6)  # what zeroFtSensor subtracts
        self.command_us = command_us
        self.calls: list[tuple[str, str, tuple]] = []
        self.now_us = START_TICK * PERIOD_US
        self.tick = START_TICK
        self.cycles = 0
        self.safety_mode = safety_mode
        self.program_running = True
        self.connected = True
        self.pstop_at_us: int | None = None
        self.servo_target: np.ndarray | None = None
        self.force: dict[str, Any] | None = None
        self.damping = 0.005
        self.gain_scaling = 1.0
        self.payload = (1.0, [0.0, 0.0, 0.05])
        self.tcp = [0.0, 0.0, tcp_offset_m, 0.0, 0.0, 0.0]
        self.watchdog_hz: float | None = None
        self.last_command_us = self.now_us
        self.watchdog_fired = False
        self.events: list[tuple[int, str, dict]] = []
        self.applied: list[tuple[str, int]] = []  # (event, index in calls when it happened)
        self._armed: list[tuple[int, int, str, dict]] = []
        self.force_entries = 0
        self._pinned: dict[int, float] = {}
        self._nan_left = 0
        self._stale_left = 0
        self._extra_us = 0
        self.contact_force = 0.0
        self._publish()

    # ---- what tests use ---------------------------------------------------------------------------------------
    def factory(self) -> RTDEFactory:
        ur = self
        return RTDEFactory(
            control=type("RTDEControlInterface", (FakeRTDEControlInterface,), {"ur": ur}),
            receive=type("RTDEReceiveInterface", (FakeRTDEReceiveInterface,), {"ur": ur}),
            dashboard=type("DashboardClient", (FakeDashboardClient,), {"ur": ur}),
        )

    def clock(self) -> float:
        return self.now_us * 1e-6

    def inject(self, event: str, *, after_cycles: int = 0, on_force_entry: int | None = None, **kw: Any) -> None:
        """``protective_stop``, ``connection_loss``, ``ft_saturation`` (axis, value), ``nan_samples`` (n),
        ``stale`` (n), ``overrun`` (extra_s), ``emergency_stop`` or ``interrupt`` (Ctrl-C during waitPeriod),
        ``after_cycles`` periods from now, or from the ``on_force_entry``-th entry into force mode (1 = first)."""
        if on_force_entry is not None:
            self._armed.append((on_force_entry, after_cycles, event, kw))
        else:
            self.events.append((self.cycles + after_cycles, event, kw))

    def _force_entered(self) -> None:
        self.force_entries += 1
        for armed in [a for a in self._armed if a[0] == self.force_entries]:
            self._armed.remove(armed)
            self.inject(armed[2], after_cycles=armed[1], **armed[3])

    def advance(self, seconds: float) -> None:
        """Time passes with the host doing something else (no command), e.g. validating a recording."""
        self.now_us += int(round(seconds * 1e6))
        self._watchdog()

    def log(self, iface: str | None = None, since: int = 0) -> list[tuple[str, tuple]]:
        return [(n, a) for i, n, a in self.calls[since:] if iface is None or i == iface]

    def commands(self, since: int = 0) -> list[str]:
        """Names of the control commands sent (what reaches the controller), in order."""
        return [n for i, n, _ in self.calls[since:] if i == "control" and n not in QUERIES]

    # ---- the simulated cell -------------------------------------------------------------------------------------
    def _record(self, iface: str, name: str, args: tuple) -> None:
        self.calls.append((iface, name, args))

    def _command(self, name: str) -> bool:
        """A command reaching the controller: False when the control script is not running."""
        if not self.connected:
            self._record("control", "reconnect (inside ur_rtde's sendCommand)", ())
            raise RuntimeError("RTDEControlInterface: Robot is disconnected, reconnecting... Error: Could not connect "
                               "to: robot at 30004, verify the IP")
        self.now_us += self.command_us + self._extra_us
        self._extra_us = 0
        if not self.program_running:
            return False
        self.last_command_us = self.now_us
        return True

    def _watchdog(self) -> None:
        if self.watchdog_hz and self.program_running and \
                self.now_us - self.last_command_us > 1e6 / self.watchdog_hz:
            self.watchdog_fired = True
            self._halt()

    def _halt(self) -> None:
        self.program_running = False
        self.servo_target = None
        self.force = None
        self.qd = np.zeros(6)

    def _apply_events(self) -> None:
        due = [e for e in self.events if e[0] <= self.cycles]
        self.events = [e for e in self.events if e[0] > self.cycles]
        for _, event, kw in due:
            self.applied.append((event, len(self.calls)))
            if event == "interrupt":
                raise KeyboardInterrupt  # Ctrl-C arriving while the loop waits for the period
            if event == "protective_stop":
                self.safety_mode = 3
                self.pstop_at_us = self.now_us
                self._halt()
            elif event == "emergency_stop":
                self.safety_mode = 7
                self._halt()
            elif event == "connection_loss":
                self.connected = False
            elif event == "ft_saturation":
                self._pinned[kw.get("axis", 2)] = kw.get("value", 50.0)
            elif event == "nan_samples":
                self._nan_left = kw.get("n", 3)
            elif event == "stale":
                self._stale_left = kw.get("n", 1)
            elif event == "overrun":
                self._extra_us = int(kw.get("extra_s", 0.003) * 1e6)
            else:
                raise ValueError(f"unknown fake event {event!r}")

    def wait_period(self, t0_us: int) -> None:
        self.now_us = max(self.now_us, t0_us + PERIOD_US)
        self.cycles += 1
        self._apply_events()
        self._watchdog()
        ticks = self.now_us // PERIOD_US - self.tick
        for _ in range(max(0, ticks)):
            self._physics()
        self.tick += max(0, ticks)
        if not self.connected:
            return  # the receive side keeps its last (stale) values
        if self._stale_left:
            self._stale_left -= 1
            return
        self._publish()

    def _physics(self) -> None:
        q_prev = self.q.copy()
        if self.safety_mode == 1 and self.program_running:
            if self.force is not None:
                f = self.force
                pen = max(0.0, -self.contact_gap_m - f["s"])
                self.contact_force = self.stiffness * pen
                err = f["wrench"][2] + self.contact_force  # commanded minus what the tool applies along z
                v = float(np.clip(err * ADMITTANCE, -f["limits"][2], f["limits"][2])) if f["selection"][2] else 0.0
                f["s"] += v * DT
                dx = np.concatenate([f["R"][:, 2] * v * DT, np.zeros(3)])
                self.q = self.q + np.linalg.lstsq(self.model.jacobian(self.q), dx, rcond=None)[0]
            elif self.servo_target is not None:
                self.q = self.servo_target.copy()
        self.qd = (self.q - q_prev) / DT

    def _publish(self) -> None:
        """One RTDE package, as the receive interface caches it."""
        force_dir = self.force["R"][:, 2] if self.force is not None else np.zeros(3)
        wrench = np.concatenate([force_dir * self.contact_force, np.zeros(3)]) if self.force is not None \
            else np.zeros(6)
        raw = wrench + self.bias + self.rng.normal(0.0, self.noise_n, 6) * np.array([1, 1, 1, 0.01, 0.01, 0.01])
        meas = raw - self.offset
        for axis, value in self._pinned.items():
            meas[axis] = value
        if self._nan_left:
            self._nan_left -= 1
            meas[:] = np.nan
        self._raw = raw
        self.pkg = {
            "timestamp": self.tick * DT, "q": self.q.tolist(), "qd": self.qd.tolist(),
            "tcp": self.model.fk_pose(self.q).tolist(), "force": meas.tolist(), "safety": self.safety_mode,
            "runtime": 2 if self.program_running else 1,
        }


def _logged(iface: str):
    def deco(fn):
        def wrapper(self, *args, **kwargs):
            self.ur._record(iface, fn.__name__, args + tuple(kwargs.values()))
            return fn(self, *args, **kwargs)

        wrapper.__name__ = fn.__name__
        wrapper.__wrapped__ = fn
        return wrapper

    return deco


class _Connects:
    ur: FakeUR
    kind = ""

    def _connect(self, hostname: str) -> None:
        if not isinstance(hostname, str):
            raise TypeError("__init__(): incompatible constructor arguments")
        ur = self.ur
        ur.attempts[self.kind] += 1
        if ur.refuse[self.kind] >= ur.attempts[self.kind]:
            raise RuntimeError(f"Error: Could not connect to: {hostname} at 30004, verify the IP")
        self.hostname = hostname


class FakeRTDEControlInterface(_Connects):
    kind = "control"

    def __init__(self, hostname, frequency=-1.0, flags=1, ur_cap_port=50002, rt_priority=0):
        self.ur._record("control", "__init__", (hostname, frequency, flags, ur_cap_port, rt_priority))
        _float("__init__", frequency)
        _int("__init__", flags)
        self._connect(hostname)
        self.ur.program_running = True  # the constructor uploads and starts the control script

    @_logged("control")
    def initPeriod(self, /):
        return timedelta(microseconds=self.ur.now_us)

    @_logged("control")
    def waitPeriod(self, arg0, /):
        if not isinstance(arg0, timedelta):
            raise TypeError("waitPeriod(): incompatible function arguments")
        self.ur.wait_period(arg0 // timedelta(microseconds=1))

    @_logged("control")
    def isConnected(self, /):
        return self.ur.connected

    @_logged("control")
    def isProgramRunning(self, /):
        return self.ur.program_running

    @_logged("control")
    def isSteady(self, /):
        return bool(np.max(np.abs(self.ur.qd)) < 1e-3) and self.ur.force is None

    @_logged("control")
    def servoJ(self, arg0, arg1, arg2, arg3, arg4, arg5, /):
        q = _seq("servoJ", arg0, 6)
        for v in (arg1, arg2, arg3, arg4, arg5):
            _float("servoJ", v)
        _within("servoJ", arg1, 0.0, 3.14)
        _within("servoJ", arg2, 0.0, 40.0)
        _within("servoJ", arg4, 0.03, 0.2)
        _within("servoJ", arg5, 100.0, 2000.0)
        if not self.ur._command("servoJ"):
            return False
        self.ur.servo_target = np.array(q)
        return True

    @_logged("control")
    def servoStop(self, a=10.0):
        _float("servoStop", a)
        ok = self.ur._command("servoStop")
        self.ur.servo_target = None
        return ok

    @_logged("control")
    def forceModeSetDamping(self, arg0, /):
        _within("forceModeSetDamping", _float("forceModeSetDamping", arg0), 0.0, 1.0)
        if self.ur._command("forceModeSetDamping"):
            self.ur.damping = float(arg0)
            return True
        return False

    @_logged("control")
    def forceModeSetGainScaling(self, arg0, /):
        _within("forceModeSetGainScaling", _float("forceModeSetGainScaling", arg0), 0.0, 2.0)
        if self.ur._command("forceModeSetGainScaling"):
            self.ur.gain_scaling = float(arg0)
            return True
        return False

    @_logged("control")
    def forceMode(self, arg0, arg1, arg2, arg3, arg4, /):
        frame = _seq("forceMode", arg0, 6)
        sel = _seq("forceMode", arg1, 6, ints=True)
        wrench = _seq("forceMode", arg2, 6)
        kind = _int("forceMode", arg3)
        limits = _seq("forceMode", arg4, 6)
        if not self.ur._command("forceMode"):
            return False
        ur = self.ur
        if ur.force is None:
            ur._force_entered()
        s = ur.force["s"] if ur.force is not None else 0.0
        ur.force = {"frame": frame, "selection": sel, "wrench": wrench, "type": kind, "limits": limits,
                    "R": rotvec_to_matrix(frame[3:]), "s": s}
        return True

    @_logged("control")
    def forceModeStop(self, /):
        ok = self.ur._command("forceModeStop")
        self.ur.force = None
        self.ur.contact_force = 0.0
        return ok

    @_logged("control")
    def zeroFtSensor(self, /):
        if not self.ur._command("zeroFtSensor"):
            return False
        self.ur.offset = self.ur._raw.copy()
        return True

    @_logged("control")
    def setPayload(self, arg0, arg1, /):
        mass = _float("setPayload", arg0)
        cog = _seq("setPayload", arg1)
        if not self.ur._command("setPayload"):
            return False
        self.ur.payload = (mass, cog)
        return True

    @_logged("control")
    def setTcp(self, arg0, /):
        tcp = _seq("setTcp", arg0, 6)
        if not self.ur._command("setTcp"):
            return False
        self.ur.tcp = tcp
        return True

    @_logged("control")
    def setWatchdog(self, min_frequency=10.0):
        hz = _float("setWatchdog", min_frequency)
        if not self.ur._command("setWatchdog"):
            return False
        self.ur.watchdog_hz = hz
        return True

    @_logged("control")
    def kickWatchdog(self, /):
        return self.ur._command("kickWatchdog")

    @_logged("control")
    def triggerProtectiveStop(self, /):
        if not self.ur._command("triggerProtectiveStop"):
            return False
        self.ur.inject("protective_stop")
        return True

    @_logged("control")
    def stopScript(self, /):
        if self.ur.connected:
            self.ur._halt()

    @_logged("control")
    def disconnect(self, /):
        pass

    @_logged("control")
    def reconnect(self, /):
        raise RuntimeError("reconnect is not expected from arto-exec")


class FakeRTDEReceiveInterface(_Connects):
    kind = "receive"

    def __init__(self, hostname, frequency=-1.0, variables=[], verbose=False, use_upper_range_registers=False,
                 rt_priority=0):
        self.ur._record("receive", "__init__", (hostname, frequency, variables, verbose,
                                                use_upper_range_registers, rt_priority))
        _float("__init__", frequency)
        self._connect(hostname)

    @_logged("receive")
    def isConnected(self, /):
        return self.ur.connected

    @_logged("receive")
    def disconnect(self, /):
        pass

    @_logged("receive")
    def getTimestamp(self, /):
        return self.ur.pkg["timestamp"]

    @_logged("receive")
    def getActualQ(self, /):
        return list(self.ur.pkg["q"])

    @_logged("receive")
    def getActualQd(self, /):
        return list(self.ur.pkg["qd"])

    @_logged("receive")
    def getActualTCPPose(self, /):
        return list(self.ur.pkg["tcp"])

    @_logged("receive")
    def getActualTCPForce(self, /):
        return list(self.ur.pkg["force"])

    @_logged("receive")
    def getSafetyMode(self, /):
        return self.ur.pkg["safety"]

    @_logged("receive")
    def getRuntimeState(self, /):
        return self.ur.pkg["runtime"]

    @_logged("receive")
    def isProtectiveStopped(self, /):
        return self.ur.pkg["safety"] == 3

    @_logged("receive")
    def isEmergencyStopped(self, /):
        return self.ur.pkg["safety"] in (6, 7)

    @_logged("receive")
    def getPayload(self, /):
        return self.ur.payload[0]

    @_logged("receive")
    def getPayloadCog(self, /):
        return list(self.ur.payload[1])


class FakeDashboardClient:
    ur: FakeUR

    def __init__(self, hostname, port=29999, verbose=False):
        self.ur._record("dashboard", "__init__", (hostname, port, verbose))
        self._up = False

    @_logged("dashboard")
    def connect(self, timeout_ms=2000):
        _int("connect", timeout_ms)
        self.ur.attempts["dashboard"] += 1
        if not self.ur.dashboard_up:
            raise RuntimeError("Timeout connecting to UR dashboard server.")
        self._up = True

    def _need(self) -> None:
        if not self._up:
            raise RuntimeError("Dashboard client is not connected")

    @_logged("dashboard")
    def isConnected(self, /):
        return self._up

    @_logged("dashboard")
    def disconnect(self, /):
        self._up = False

    @_logged("dashboard")
    def getSerialNumber(self, /):
        self._need()
        return self.ur.serial

    @_logged("dashboard")
    def getRobotModel(self, /):
        self._need()
        return self.ur.robot_model

    @_logged("dashboard")
    def polyscopeVersion(self, /):
        self._need()
        return self.ur.version

    @_logged("dashboard")
    def closeSafetyPopup(self, /):
        self._need()

    @_logged("dashboard")
    def unlockProtectiveStop(self, /):
        self._need()
        ur = self.ur
        if ur.safety_mode != 3:
            raise RuntimeError("Unlock protective stop failure: Cannot unlock protective stop, robot is not in a "
                               "protective stop")
        if ur.now_us - (ur.pstop_at_us or 0) < 5_000_000:
            raise RuntimeError("Unlock protective stop failure: Cannot unlock protective stop until 5s after "
                               "occurrence. Always inspect cause of protective stop before unlocking")
        ur.safety_mode = 1
        ur._publish()
