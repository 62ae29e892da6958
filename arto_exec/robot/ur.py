"""The real UR5e over ur_rtde 1.6.5: ``--robot ur://HOST?station=FILE``.

A thin layer over ``RTDEControlInterface``/``RTDEReceiveInterface``/``DashboardClient`` (positional arguments, as
the bindings require) that adds what a test cell needs around them:

- connecting with a bounded retry, and refusing an arm that is stopped, of another model, or another serial number;
- every command checked before it leaves (servo steps within the station speed factor, force-mode wrench within the
  station force limits, servoJ lookahead/gain within their documented ranges), damping and gain scaling set before
  force mode is entered, ``zeroFtSensor`` only at rest after the payload is set;
- faults latched: after a protective stop, a lost connection or a refused command nothing but the stops is sent,
  and motion never resumes by itself (a new ``connect()`` is an explicit operator decision);
- any exception inside a motion call (including Ctrl-C arriving during ``waitPeriod``) stops force mode and servo
  before it propagates; ``stop()`` never raises;
- the watchdog armed at connect and kicked every cycle; between actuations (no servo, no force mode) a keep-alive
  thread kicks it so validation may take longer than the watchdog period;
- loop timing statistics (period, jitter, overruns, stale or missed controller samples) for each recording.

ur_rtde reconnects by itself inside a command when the link dropped, so the link is checked before every command
and nothing is sent over a link seen down; the controller's watchdog then stops the arm.
"""

from __future__ import annotations

import functools
import math
import threading
import time
import urllib.parse
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

from ..errors import InputError, InputProblem, RobotFault
from ..planning.ur5e import QD_MAX
from .hande import HandE
from .protocol import (
    PERIOD_S,
    SAFETY_NAMES,
    SAFETY_NORMAL,
    SAFETY_PROTECTIVE_STOP,
    SAFETY_REDUCED,
    SAFETY_ROBOT_EMERGENCY_STOP,
    SAFETY_SYSTEM_EMERGENCY_STOP,
    Gripper,
    RobotState,
)
from .station import (
    DAMPING_RANGE,
    GAIN_SCALING_RANGE,
    PAYLOAD_MAX_KG,
    SERVO_GAIN_RANGE,
    SERVO_LOOKAHEAD_RANGE,
    Station,
    resolve_station,
)
from .supervisor import PROTECTIVE_STOP_ADVICE

RTDE_FREQUENCY_HZ = 500.0  # e-Series; the recordings and the validators are 500 Hz
UNLOCK_REFUSED_S = 5.0  # the controller refuses to unlock a protective stop earlier
STEP_TOLERANCE = 1.1  # servo steps may exceed speed_factor * joint limit by 10 % (sampling of the planned profile)
FIRST_TARGET_TOL_RAD = 0.05  # the first target of a stream must start where the arm is
AT_REST_QD = 0.01  # rad/s: zeroing the F/T sensor needs the arm at rest
REST_WAIT_READS = 500  # wait up to about 1 s (one read per 2 ms) for the arm to come to rest before zeroing
ZERO_MAX_READING_N = 20.0  # a larger reading before zeroing means contact or a wrong payload
STALE_LIMIT = 25  # consecutive reads with a frozen controller timestamp (50 ms): the data stream stalled
MAX_COMPLIANT_SPEED = (0.25, 1.0)  # m/s, rad/s: force-mode speed limits on the compliant axes
EMERGENCY_ADVICE = "release the emergency stop, then power on and re-run the procedure"


@dataclass(frozen=True)
class RTDEFactory:
    """How the backend builds its three ur_rtde objects (tests inject fakes with the same signatures)."""

    control: Callable[..., Any]
    receive: Callable[..., Any]
    dashboard: Callable[..., Any]


def real_rtde() -> RTDEFactory:
    import dashboard_client
    import rtde_control
    import rtde_receive

    return RTDEFactory(rtde_control.RTDEControlInterface, rtde_receive.RTDEReceiveInterface,
                       dashboard_client.DashboardClient)


class NoGripper:
    """The station has no gripper: any gripper action is a fault, not a silent no-op."""

    def _refuse(self, *args: Any, **kwargs: Any) -> Any:
        raise RobotFault("this station has no gripper (station gripper.type: none)", code="gripper")

    activate = move = position = object_detected = _refuse


class LoopTiming:
    """Statistics of the host's 500 Hz loop and of the controller's sample clock."""

    def __init__(self, period: float = PERIOD_S) -> None:
        self.period = period
        self.reset()

    def reset(self) -> None:
        self._start: float | None = None
        self._periods: list[float] = []
        self._work: list[float] = []
        self._overruns = 0
        self._last_ts: float | None = None
        self._frozen = 0
        self._stale = 0
        self._missed = 0
        self._ts_dt: list[float] = []

    def cycle_start(self, now: float) -> None:
        if self._start is not None:
            self._periods.append(now - self._start)
        self._start = now

    def before_wait(self, now: float) -> None:
        if self._start is None:
            return
        work = now - self._start
        self._work.append(work)
        if work > self.period:
            self._overruns += 1

    def idle(self) -> None:
        """The loop paused on purpose (between motions): the next cycle starts a new series."""
        self._start = None
        self._last_ts = None
        self._frozen = 0

    def sample(self, controller_t: float) -> int:
        """Record a controller timestamp; return how many consecutive reads it has been frozen."""
        if self._last_ts is None:
            self._last_ts = controller_t
            return 0
        dt = controller_t - self._last_ts
        if dt <= 0.0:
            self._stale += 1
            self._frozen += 1
            return self._frozen
        self._frozen = 0
        self._ts_dt.append(dt)
        self._missed += max(0, int(round(dt / self.period)) - 1)
        self._last_ts = controller_t
        return 0

    def stats(self) -> dict[str, Any]:
        p = np.asarray(self._periods)
        w = np.asarray(self._work)
        d = np.asarray(self._ts_dt)

        def f(a: np.ndarray, fn: Callable[[np.ndarray], Any]) -> float | None:
            return float(fn(a)) if len(a) else None

        return {
            "period_target_s": self.period,
            "cycles": len(w),
            "period_mean_s": f(p, np.mean), "period_std_s": f(p, np.std),
            "period_min_s": f(p, np.min), "period_max_s": f(p, np.max),
            "jitter_max_s": f(p, lambda a: np.max(np.abs(a - self.period))),
            "work_mean_s": f(w, np.mean), "work_max_s": f(w, np.max),
            "overruns": self._overruns,
            "controller_dt_mean_s": f(d, np.mean),
            "stale_samples": self._stale, "missed_samples": self._missed,
        }


def _stops_on_error(method: Callable) -> Callable:
    """Any exception out of a motion call (RobotFault, a bug, Ctrl-C during waitPeriod) stops motion first."""

    @functools.wraps(method)
    def wrapper(self: "URRobot", *args: Any, **kwargs: Any) -> Any:
        try:
            return method(self, *args, **kwargs)
        except BaseException:
            self.stop()
            raise

    return wrapper


def _vec(name: str, values: Sequence[float], n: int) -> list[float]:
    out = [float(v) for v in values]
    if len(out) != n or not all(math.isfinite(v) for v in out):
        raise ValueError(f"{name} must be {n} finite numbers, got {list(values)!r}")
    return out


def _in_range(name: str, value: float, rng: tuple[float, float]) -> float:
    v = float(value)
    if not (math.isfinite(v) and rng[0] <= v <= rng[1]):
        raise ValueError(f"{name} {value!r} is outside the documented range [{rng[0]:g}, {rng[1]:g}]")
    return v


class URRobot:
    """The ``Robot`` protocol on a real UR5e (or URSim) through ur_rtde."""

    backend = "ur"

    def __init__(self, host: str, *, station: Station | str | Path | None = None,
                 rtde_factory: RTDEFactory | None = None, gripper: Gripper | None = None,
                 clock: Callable[[], float] = time.perf_counter, sleep: Callable[[float], None] = time.sleep,
                 keepalive: bool = True) -> None:
        self.host = host
        self.station = resolve_station(station) or Station(host=host)
        self._factory = rtde_factory
        self._clock = clock
        self._sleep = sleep
        self._keepalive = keepalive
        if gripper is None:
            st = self.station
            gripper = NoGripper() if st.gripper == "none" else HandE(
                host, st.gripper_port, st.gripper_timeout_s, activation_timeout=st.gripper_activation_timeout_s,
                move_timeout=st.gripper_move_timeout_s)
        self.gripper = gripper
        self.timing = LoopTiming()
        self._lock = threading.RLock()
        self._c: Any = None
        self._r: Any = None
        self._d: Any = None
        self._info: dict[str, Any] = {}
        self._keeper: threading.Thread | None = None
        self._keeper_stop = threading.Event()
        self._reset_session()

    def _reset_session(self) -> None:
        self._fault: RobotFault | None = None
        self._pstop_at: float | None = None
        self._servoing = False
        self._in_force_mode = False
        self._damping_set = False
        self._gain_set = False
        self._payload_known = False
        self._ft_zeroed = False
        self._last_target: np.ndarray | None = None
        self._cycle_pending = False  # wait_period ran and its sample has not been read yet
        self.timing.reset()

    # ---- settings the motion layer should use -------------------------------------------------------------------
    @property
    def servo_lookahead_s(self) -> float:
        return self.station.servo_lookahead_s

    @property
    def servo_gain(self) -> float:
        return self.station.servo_gain

    @property
    def max_step_rad(self) -> np.ndarray:
        """Largest per-joint change between two servo targets the station speed factor allows."""
        return self.station.speed_factor * QD_MAX * PERIOD_S * STEP_TOLERANCE + 1e-9

    # ---- connection -----------------------------------------------------------------------------------------------
    def connect(self) -> None:
        """Open the RTDE links (bounded retry), check the arm, arm the watchdog, set TCP and payload."""
        self.close()
        self._reset_session()
        self._info = {}
        factory = self._factory or real_rtde()
        self._r = self._with_retries(lambda: factory.receive(self.host, RTDE_FREQUENCY_HZ),
                                     "RTDE receive interface (port 30004)")
        try:
            self._check_safety_at_connect()
            self._connect_dashboard(factory)
            # The control interface uploads and starts its script (killing any program running on the controller).
            self._c = self._with_retries(lambda: factory.control(self.host, RTDE_FREQUENCY_HZ),
                                         "RTDE control interface (script upload, ports 30002/30004)")
            st = self.station
            self._setup("setWatchdog", float(st.watchdog_min_hz))
            if st.tcp_offset is not None:
                self._setup("setTcp", list(st.tcp_offset))
            if st.payload_kg is not None:
                self.set_payload(st.payload_kg, st.payload_cog_m or (0.0, 0.0, 0.0))
            else:  # the installation's payload stands; record it, so the report says which one was used
                self._payload_known = True
                self._info["payload_from_controller"] = {"mass_kg": self._r.getPayload(),
                                                         "cog_m": list(self._r.getPayloadCog())}
        except BaseException:
            self.close()
            raise
        if self._keepalive:
            self._start_keeper()

    def _with_retries(self, make: Callable[[], Any], what: str) -> Any:
        attempts = self.station.connect_attempts
        last: Exception | None = None
        for attempt in range(1, attempts + 1):
            try:
                return make()
            except RuntimeError as exc:  # what ur_rtde raises at once when nothing answers
                last = exc
                if attempt < attempts:
                    self._sleep(self.station.connect_retry_s)
        raise RobotFault(
            f"could not connect the {what} to the UR controller at {self.host} after {attempts} attempt"
            f"{'s' if attempts > 1 else ''} ({last}): check that the robot is powered on and reachable, the pendant "
            "is in Remote Control mode and no other program holds the RTDE connection", code="connect_failed")

    def _check_safety_at_connect(self) -> None:
        mode = int(self._r.getSafetyMode())
        if mode in (SAFETY_NORMAL, SAFETY_REDUCED):
            return
        name = SAFETY_NAMES.get(mode, f"safety mode {mode}")
        raise RobotFault(f"the robot at {self.host} is in {name}; {self._advice(mode)}", code="safety_stop")

    def _connect_dashboard(self, factory: RTDEFactory) -> None:
        st = self.station
        try:
            d = factory.dashboard(self.host)
            d.connect()
            self._d = d
            self._info.update(serial_number=d.getSerialNumber(), robot_model=d.getRobotModel(),
                              controller_version=d.polyscopeVersion())
        except RuntimeError as exc:  # information only: the dashboard is not needed to move
            self._info["dashboard"] = f"unavailable: {exc}"
            return
        model = str(self._info["robot_model"]).strip()
        if model and not model.upper().startswith("UR5"):
            raise RobotFault(f"the robot at {self.host} is a {model}: the planning model is a UR5e", code="wrong_robot")
        version = str(self._info["controller_version"])
        major = next((int(tok.split(".")[0]) for tok in version.split() if tok[:1].isdigit()), None)
        if major is not None and major < 5:
            raise RobotFault(f"controller software {version!r} is a CB-series one (125 Hz): the recordings and "
                             "validators need an e-Series controller at 500 Hz", code="wrong_robot")
        serial = str(self._info["serial_number"]).strip()
        if st.serial_number and serial != st.serial_number:
            raise RobotFault(f"the robot at {self.host} has serial number {serial}, the station file "
                             f"{st.file} describes {st.serial_number}: wrong station file or wrong host",
                             code="wrong_robot")

    def _setup(self, name: str, *args: Any) -> None:
        if not self._command(name, *args):
            raise self._latch(RobotFault(f"the controller refused {name}: {self._refusal_hint()}",
                                         code="command_refused"))

    def close(self) -> None:
        """Stop motion, end the control script, disconnect. Never raises."""
        self._stop_keeper()
        self.stop()
        c, r, d = self._c, self._r, self._d
        self._c = self._r = self._d = None
        if c is not None and self._link_up(c):
            for name in ("stopScript", "disconnect"):
                try:
                    getattr(c, name)()
                except Exception:
                    pass
        for obj in (r, d):
            if obj is not None:
                try:
                    obj.disconnect()
                except Exception:
                    pass
        close = getattr(self.gripper, "close", None)
        if close is not None:
            try:
                close()
            except Exception:
                pass

    def info(self) -> dict[str, Any]:
        st = self.station
        return {
            "backend": self.backend, "host": self.host, "ur_rtde": "1.6.5", "station": st.id,
            "station_file": st.file, "tool": st.tool, "tcp_offset": st.tcp_offset, "payload_kg": st.payload_kg,
            "payload_cog_m": st.payload_cog_m, "speed_factor": st.speed_factor, "max_force_n": st.max_force_n,
            "max_torque_nm": st.max_torque_nm, "servo_lookahead_s": st.servo_lookahead_s,
            "servo_gain": st.servo_gain, "force_damping": st.force_damping,
            "force_gain_scaling": st.force_gain_scaling, "watchdog_min_hz": st.watchdog_min_hz,
            "serial_number": None, "robot_model": None, "controller_version": None, **self._info,
        }

    # ---- the 500 Hz cycle -------------------------------------------------------------------------------------------
    @_stops_on_error
    def init_period(self) -> Any:
        self._raise_if_faulted()
        self.timing.cycle_start(self._clock())
        return self._c.initPeriod()

    @_stops_on_error
    def wait_period(self, t_start: Any) -> None:
        self._raise_if_faulted()
        self._command("kickWatchdog")
        self.timing.before_wait(self._clock())
        self._c.waitPeriod(t_start)
        self._cycle_pending = True

    @_stops_on_error
    def state(self) -> RobotState:
        """One sample. A protective stop or other safety stop is latched and *returned* (so it is recorded and the
        supervisor names it); a lost connection raises at once (there is no sample to return)."""
        r, c = self._r, self._c
        if r is None or c is None:
            raise RuntimeError("URRobot.state() before connect()")
        try:
            if not (r.isConnected() and c.isConnected()):
                raise RuntimeError("isConnected() is false")
            t = float(r.getTimestamp())
            s = RobotState(
                t=t, q=np.array(r.getActualQ(), float), qd=np.array(r.getActualQd(), float),
                tcp_pose=np.array(r.getActualTCPPose(), float), tcp_force=np.array(r.getActualTCPForce(), float),
                safety_mode=int(r.getSafetyMode()), program_running=bool(c.isProgramRunning()),
                connected=True, extra={"runtime_state": int(r.getRuntimeState())},
            )
        except RuntimeError as exc:
            raise self._latch(RobotFault(f"connection to the robot lost ({self.host}: {exc}); the controller's "
                                         "watchdog stops the arm", code="connection_lost")) from None
        if self._cycle_pending:  # only samples read once per cycle say anything about the controller's clock
            self._cycle_pending = False
            if self.timing.sample(t) > STALE_LIMIT:
                raise self._latch(RobotFault(f"connection to the robot lost: no new sample from {self.host} for "
                                             f"{STALE_LIMIT * PERIOD_S * 1e3:.0f} ms", code="connection_lost"))
        self._check_state(s)
        return s

    def _check_state(self, s: RobotState) -> None:
        if s.safety_mode not in (SAFETY_NORMAL, SAFETY_REDUCED):
            name = SAFETY_NAMES.get(s.safety_mode, f"safety mode {s.safety_mode}")
            if s.safety_mode == SAFETY_PROTECTIVE_STOP and self._pstop_at is None:
                self._pstop_at = self._clock()
            self._latch(RobotFault(f"robot in {name}; {self._advice(s.safety_mode)}", code="safety_stop"))
        elif not s.program_running:
            self._latch(RobotFault("robot program no longer running (stopped on the pendant, by the watchdog or by "
                                   "the controller)", code="program_stopped"))
        else:
            f = s.tcp_force
            if np.all(np.isfinite(f)) and (np.linalg.norm(f[:3]) > self.station.max_force_n
                                            or np.linalg.norm(f[3:]) > self.station.max_torque_nm):
                self.stop()  # at once, not at the next call
                self._latch(RobotFault(
                    f"measured wrench |F| {np.linalg.norm(f[:3]):.1f} N, |T| {np.linalg.norm(f[3:]):.2f} N m exceeds "
                    f"the station limits {self.station.max_force_n:g} N / {self.station.max_torque_nm:g} N m",
                    code="force_limit"))

    # ---- commands -----------------------------------------------------------------------------------------------------
    @_stops_on_error
    def servo_j(self, q: Sequence[float], lookahead_time: float | None = None, gain: float | None = None) -> None:
        self._raise_if_faulted()
        target = np.array(_vec("servo_j target", q, 6))
        look = _in_range("servoJ lookahead_time", self.servo_lookahead_s if lookahead_time is None
                         else lookahead_time, SERVO_LOOKAHEAD_RANGE)
        g = _in_range("servoJ gain", self.servo_gain if gain is None else gain, SERVO_GAIN_RANGE)
        self._check_step(target)
        self._send("servoJ", target.tolist(), 0.0, 0.0, PERIOD_S, look, g)
        self._servoing = True
        self._last_target = target

    def _check_step(self, target: np.ndarray) -> None:
        if self._servoing and self._last_target is not None:
            step = np.abs(target - self._last_target)
            limit = self.max_step_rad
            what = f"above the station speed factor {self.station.speed_factor:g}"
        else:
            step = np.abs(target - np.array(self._r.getActualQ(), float))
            limit = np.full(6, FIRST_TARGET_TOL_RAD)
            what = "away from where the arm is (the first target of a stream must start there)"
        if np.any(step > limit):
            j = int(np.argmax(step - limit))
            raise self._latch(RobotFault(f"servoJ target moves joint {j + 1} by {step[j]:.4f} rad in one cycle, "
                                         f"{what}: refused before it reached the robot", code="servo_step"))

    def servo_stop(self) -> None:
        self._servoing = False
        self._last_target = None
        self._stop_call("servoStop")
        self.timing.idle()

    @_stops_on_error
    def force_mode_set_damping(self, damping: float) -> None:
        self._raise_if_faulted()
        self._send("forceModeSetDamping", _in_range("force-mode damping", damping, DAMPING_RANGE))
        self._damping_set = True

    @_stops_on_error
    def force_mode_set_gain_scaling(self, scaling: float) -> None:
        self._raise_if_faulted()
        self._send("forceModeSetGainScaling", _in_range("force-mode gain scaling", scaling, GAIN_SCALING_RANGE))
        self._gain_set = True

    @_stops_on_error
    def force_mode(self, task_frame: Sequence[float], selection: Sequence[int], wrench: Sequence[float],
                   frame_type: int, limits: Sequence[float]) -> None:
        self._raise_if_faulted()
        frame = _vec("force_mode task_frame", task_frame, 6)
        sel = [int(v) for v in selection]
        w = _vec("force_mode wrench", wrench, 6)
        lim = _vec("force_mode limits", limits, 6)
        if len(sel) != 6 or any(v not in (0, 1) for v in sel) or any(float(a) != b for a, b in zip(selection, sel)):
            raise ValueError(f"force_mode selection must be six 0/1 values, got {list(selection)!r}")
        if int(frame_type) not in (1, 2, 3):
            raise ValueError(f"force_mode type must be 1, 2 or 3, got {frame_type!r}")
        if any(v <= 0 for v in lim):
            raise ValueError(f"force_mode limits must be positive, got {lim!r}")
        st = self.station
        fmag, tmag = math.hypot(*w[:3]), math.hypot(*w[3:])
        if fmag > st.max_force_n or tmag > st.max_torque_nm:
            raise self._latch(RobotFault(f"force mode commands |F| {fmag:.1f} N, |T| {tmag:.2f} N m above the station "
                                         f"limits {st.max_force_n:g} N / {st.max_torque_nm:g} N m: refused",
                                         code="force_limit"))
        for axis in range(6):
            cap = MAX_COMPLIANT_SPEED[axis // 3]
            if sel[axis] and lim[axis] > cap:
                raise ValueError(f"force_mode speed limit {lim[axis]:g} on compliant axis {axis} exceeds {cap:g}")
        if not self._in_force_mode:
            if not self._ft_zeroed:
                raise self._latch(RobotFault("force mode refused: the F/T sensor was not zeroed (zero_ft_sensor) at "
                                             "rest after the payload was set", code="ft_not_zeroed"))
            # Damping and gain scaling only take effect when set before force mode is entered.
            if not self._damping_set:
                self.force_mode_set_damping(st.force_damping)
            if not self._gain_set:
                self.force_mode_set_gain_scaling(st.force_gain_scaling)
        self._send("forceMode", frame, sel, w, int(frame_type), lim)
        self._in_force_mode = True

    def force_mode_stop(self) -> None:
        self._in_force_mode = False
        self._damping_set = self._gain_set = False
        self._stop_call("forceModeStop")

    @_stops_on_error
    def zero_ft_sensor(self) -> None:
        self._raise_if_faulted()
        if self._in_force_mode:
            raise RuntimeError("zero_ft_sensor() in force mode: zero at rest, out of contact, before force mode")
        if not self._payload_known:
            raise RuntimeError("zero_ft_sensor() before the payload was set")
        for _ in range(REST_WAIT_READS):  # the arm may still be settling after servoStop
            qd = np.abs(np.array(self._r.getActualQd(), float))
            if np.max(qd) <= AT_REST_QD:
                break
            self._sleep(PERIOD_S)
        if np.max(qd) > AT_REST_QD:
            raise self._latch(RobotFault(f"F/T zeroing refused: the arm is moving ({np.max(qd):.3f} rad/s); it must "
                                         "be at rest, out of contact", code="ft_zero"))
        f = np.linalg.norm(np.array(self._r.getActualTCPForce(), float)[:3])
        if f > ZERO_MAX_READING_N:
            raise self._latch(RobotFault(f"F/T zeroing refused: the sensor reads {f:.1f} N at rest; the tool may be in "
                                         f"contact or the payload ({self.station.payload_kg} kg) is wrong",
                                         code="ft_zero"))
        self._setup("zeroFtSensor")
        self._ft_zeroed = True

    @_stops_on_error
    def set_payload(self, mass: float, cog: Sequence[float]) -> None:
        self._raise_if_faulted()
        m = _in_range("payload mass", mass, (0.0, PAYLOAD_MAX_KG))
        self._setup("setPayload", m, _vec("payload cog", cog, 3))
        self._payload_known = True
        self._ft_zeroed = False  # the F/T offset depends on the payload: zero again

    # ---- safety -------------------------------------------------------------------------------------------------------
    def stop(self) -> None:
        """Stop force mode and servo now; never raises. Over a link seen down nothing is sent (the watchdog stops
        the arm), as ur_rtde would otherwise reconnect and re-upload its script from inside the stop."""
        self._servoing = False
        self._last_target = None
        self._in_force_mode = False
        self._damping_set = self._gain_set = False
        self._stop_call("forceModeStop")
        self._stop_call("servoStop")
        self.timing.idle()

    def ready(self) -> bool:
        if self._fault is not None or self._r is None or self._c is None:
            return False
        try:
            s = self.state()
        except Exception:
            return False
        return self._fault is None and s.safety_mode in (SAFETY_NORMAL, SAFETY_REDUCED) and s.program_running

    @property
    def fault(self) -> RobotFault | None:
        """The latched fault, if any: nothing but the stops is sent until the next ``connect()``."""
        return self._fault

    def unlock_protective_stop(self) -> None:
        """Operator action: unlock a protective stop through the dashboard (refused for 5 s after it occurred).

        Motion does not resume: the fault stays latched and the procedure must be re-run after ``connect()``.
        """
        if self._pstop_at is None:
            raise RobotFault("no protective stop to unlock", code="unlock_refused")
        wait = UNLOCK_REFUSED_S - (self._clock() - self._pstop_at)
        if wait > 0:
            raise RobotFault(f"the controller refuses to unlock a protective stop within {UNLOCK_REFUSED_S:g} s of it; "
                             f"inspect the cause and try again in {wait:.1f} s", code="unlock_refused")
        if self._d is None:
            raise RobotFault("the dashboard server is not connected: unlock on the teach pendant",
                             code="unlock_refused")
        try:
            self._d.closeSafetyPopup()
            self._d.unlockProtectiveStop()
        except RuntimeError as exc:
            raise RobotFault(f"unlocking the protective stop failed: {exc}", code="unlock_refused") from None

    # ---- timing ---------------------------------------------------------------------------------------------------------
    def timing_stats(self) -> dict[str, Any]:
        return self.timing.stats()

    def reset_timing(self) -> None:
        self.timing.reset()

    # ---- watchdog keep-alive ----------------------------------------------------------------------------------------
    def keep_alive(self) -> bool:
        """Kick the watchdog between motions (no servo, no force mode, no fault); True when it kicked."""
        if self._fault is not None or self._c is None or self._servoing or self._in_force_mode:
            return False
        try:
            with self._lock:
                if not self._link_up(self._c):
                    return False
                return bool(self._c.kickWatchdog())
        except Exception:
            return False

    def _start_keeper(self) -> None:
        self._keeper_stop.clear()
        interval = 0.25 / self.station.watchdog_min_hz

        def run() -> None:
            while not self._keeper_stop.wait(interval):
                self.keep_alive()

        self._keeper = threading.Thread(target=run, name="ur-watchdog-keepalive", daemon=True)
        self._keeper.start()

    def _stop_keeper(self) -> None:
        self._keeper_stop.set()
        if self._keeper is not None and self._keeper is not threading.current_thread():
            self._keeper.join(timeout=1.0)
        self._keeper = None

    # ---- plumbing ---------------------------------------------------------------------------------------------------
    def _raise_if_faulted(self) -> None:
        if self._fault is not None:
            raise self._fault
        if self._c is None:
            raise RuntimeError("URRobot used before connect()")

    def _latch(self, fault: RobotFault) -> RobotFault:
        if self._fault is None:
            self._fault = fault
        return fault

    @staticmethod
    def _link_up(obj: Any) -> bool:
        try:
            return bool(obj.isConnected())
        except Exception:
            return False

    def _command(self, name: str, *args: Any) -> bool:
        """Send one control command over a link checked up; a dropped link latches connection_lost."""
        with self._lock:
            if not self._link_up(self._c):
                raise self._latch(RobotFault(f"connection to the robot lost ({self.host}) before {name}; the "
                                             "controller's watchdog stops the arm", code="connection_lost"))
            try:
                return bool(getattr(self._c, name)(*args))
            except RuntimeError as exc:
                raise self._latch(RobotFault(f"connection to the robot lost during {name} ({exc})",
                                             code="connection_lost")) from None

    def _send(self, name: str, *args: Any) -> None:
        if not self._command(name, *args):
            raise self._latch(RobotFault(f"the controller did not accept {name}: {self._refusal_hint()}",
                                         code="command_refused"))

    def _refusal_hint(self) -> str:
        try:
            mode = int(self._r.getSafetyMode())
        except Exception:
            mode = None
        if mode is not None and mode not in (SAFETY_NORMAL, SAFETY_REDUCED):
            return f"robot in {SAFETY_NAMES.get(mode, mode)}; {self._advice(mode)}"
        return "the rtde_control script is not running (stopped on the pendant or by the watchdog, or not in Remote " \
               "Control mode)"

    def _stop_call(self, name: str) -> None:
        c = self._c
        if c is None:
            return
        try:
            with self._lock:
                if self._link_up(c):
                    getattr(c, name)()
        except Exception:  # a stop must never mask the fault being handled
            pass

    @staticmethod
    def _advice(mode: int) -> str:
        if mode == SAFETY_PROTECTIVE_STOP:
            return PROTECTIVE_STOP_ADVICE
        if mode in (SAFETY_SYSTEM_EMERGENCY_STOP, SAFETY_ROBOT_EMERGENCY_STOP):
            return EMERGENCY_ADVICE
        return "clear the cause on the teach pendant, then re-run the procedure"


# ---- the backend factory ------------------------------------------------------------------------------------------
def parse_ur_url(url: str) -> tuple[str, str | None]:
    """``ur://HOST[?station=FILE]`` -> (host, station path or None); InputError otherwise."""
    parts = urllib.parse.urlsplit(url)
    bad = parts.scheme != "ur" or not parts.hostname or parts.path not in ("", "/") or parts.port is not None
    query = urllib.parse.parse_qs(parts.query, keep_blank_values=True)
    unknown = sorted(set(query) - {"station"})
    if bad or unknown or len(query.get("station", [])) > 1:
        why = f"unknown option {unknown[0]!r}" if unknown and not bad else "expected ur://HOST[?station=FILE]"
        raise InputError(InputProblem("--robot", 0, 0, url, why))
    station = query.get("station", [None])[0]
    return parts.hostname, station or None


def make_ur(url: str, *, cockpit: Any = None, seed: int | None = None, faults: Any = None,
            station: Station | str | Path | None = None) -> URRobot:
    """The ``ur`` backend: a real robot needs a station file; fault injection is refused. ``seed`` is unused."""
    if faults:
        raise InputError(InputProblem("--fault", 0, 0, ",".join(map(str, faults)),
                                      "fault injection is refused on a real robot"))
    host, from_url = parse_ur_url(url)
    if station is not None and from_url is not None:
        raise InputError(InputProblem("--robot", 0, 0, url, "station given twice (in the URL and as an option)"))
    st = resolve_station(station if station is not None else from_url)
    if st is None:
        raise InputError(InputProblem("--robot", 0, 0, url, "a real robot needs a station file (payload, TCP, force "
                                      "limits): ur://HOST?station=FILE, see procedures/stations/example_station.yaml"))
    problems = []
    if st.host is not None and st.host != host:
        problems.append(st.problem(("robot", "host"), f"the station is {st.host}, the URL names {host}: wrong station "
                                                      "file or wrong host"))
    if cockpit is not None:
        problems += st.check_cockpit(cockpit)
    if problems:
        raise InputError(problems)
    return URRobot(host, station=st)
