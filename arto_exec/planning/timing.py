"""Time-optimal, jerk-limited timing with Ruckig (community edition, offline) and sampling at the 500 Hz servo rate.

Intermediate waypoints in the community edition call a cloud API, so a path is timed as a chain of single
rest-to-rest segments. With phase synchronization every joint of a segment follows one scaled profile, so the
samples stay exactly on the straight joint-space segment that was collision-checked. Durations are discretized to
whole 2 ms cycles, so every waypoint falls on a sample. Ruckig does not enforce position limits: the extrema of each
segment are checked here. Samples are evaluated from Ruckig's own phase profiles in one numpy pass.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from ruckig import DurationDiscretization, InputParameter, Result, Ruckig, RuckigError, Synchronization, Trajectory

from ..errors import PlanningError
from .ur5e import QD_MAX, QDD_MAX, QDDD_MAX

SAMPLE_DT = 0.002  # UR e-Series RTDE / servoJ period
RESIDUAL = 1e-9  # |v|, |a| below this at a segment end are Ruckig round-off: clamped to 0
# Straight TCP lines in and out of a control, at full speed factor (scaled like the joint limits).
LINE_SPEED_M_S = 0.25
LINE_ACC_M_S2 = 1.0
LINE_JERK_M_S3 = 10.0


@dataclass(frozen=True)
class Limits:
    velocity: np.ndarray
    acceleration: np.ndarray
    jerk: np.ndarray

    @classmethod
    def ur5e(cls, speed_factor: float) -> "Limits":
        if not 0 < speed_factor <= 1:
            raise ValueError(f"speed_factor must be in (0, 1], got {speed_factor}")
        return cls(QD_MAX * speed_factor, QDD_MAX * speed_factor, QDDD_MAX * speed_factor)


@dataclass
class Samples:
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray


def _evaluate(traj: Trajectory, n_dof: int, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Position, velocity, acceleration (len(times), n_dof) of a single-section Ruckig trajectory."""
    pos = np.empty((len(times), n_dof))
    vel = np.empty_like(pos)
    acc = np.empty_like(pos)
    for k, prof in enumerate(traj.profiles[0]):
        if prof.brake.duration > 0:  # never for rest-to-rest segments; kept exact by Ruckig itself if it happens
            for i, tt in enumerate(times):
                p, v, a = traj.at_time(float(tt))
                pos[i, k], vel[i, k], acc[i, k] = p[k], v[k], a[k]
            continue
        starts = np.concatenate([[0.0], np.cumsum(prof.t)])
        ph = np.clip(np.searchsorted(starts, times, side="right") - 1, 0, 6)
        dt = np.minimum(times - starts[ph], np.asarray(prof.t)[ph])
        j = np.asarray(prof.j)[ph]
        a0, v0, p0 = np.asarray(prof.a)[ph], np.asarray(prof.v)[ph], np.asarray(prof.p)[ph]
        pos[:, k] = p0 + dt * (v0 + dt * (a0 / 2 + dt * j / 6))
        vel[:, k] = v0 + dt * (a0 + dt * j / 2)
        acc[:, k] = a0 + dt * j
    return pos, vel, acc


def _rest_to_rest(start: np.ndarray, goal: np.ndarray, vmax, amax, jmax) -> Trajectory:
    n = len(start)
    otg = Ruckig(n, SAMPLE_DT)
    inp = InputParameter(n)
    inp.current_position, inp.target_position = list(map(float, start)), list(map(float, goal))
    inp.current_velocity = inp.current_acceleration = [0.0] * n
    inp.target_velocity = inp.target_acceleration = [0.0] * n
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = list(map(float, vmax)), list(map(float, amax)), list(
        map(float, jmax))
    inp.synchronization = Synchronization.Phase
    inp.duration_discretization = DurationDiscretization.Discrete
    traj = Trajectory(n)
    try:
        result = otg.calculate(inp, traj)
    except RuckigError as exc:
        raise PlanningError(f"trajectory timing failed: {exc}", code="timing") from None
    if result not in (Result.Working, Result.Finished):
        raise PlanningError(f"trajectory timing failed: {result}", code="timing")
    return traj


def time_path(waypoints: np.ndarray, limits: Limits, q_min: np.ndarray, q_max: np.ndarray,
              joint_names: tuple[str, ...]) -> Samples:
    """Chain rest-to-rest segments through ``waypoints`` (K, 6) and sample them every 2 ms."""
    waypoints = np.atleast_2d(np.asarray(waypoints, float))
    ts, qs, vs, as_ = [np.zeros(1)], [waypoints[:1]], [np.zeros((1, 6))], [np.zeros((1, 6))]
    t0 = 0.0
    for a, b in zip(waypoints[:-1], waypoints[1:]):
        if np.max(np.abs(b - a)) < 1e-12:
            continue
        traj = _rest_to_rest(a, b, limits.velocity, limits.acceleration, limits.jerk)
        for k, ext in enumerate(traj.position_extrema):
            if ext.min < q_min[k] - 1e-9 or ext.max > q_max[k] + 1e-9:
                raise PlanningError(f"joint limit: {joint_names[k]} would reach "
                                    f"{np.rad2deg(ext.min if ext.min < q_min[k] else ext.max):.1f} deg",
                                    code="joint_limit")
        n = int(round(traj.duration / SAMPLE_DT))
        times = np.arange(1, n + 1) * SAMPLE_DT
        p, v, acc = _evaluate(traj, 6, np.minimum(times, traj.duration))
        p[-1], v[-1], acc[-1] = b, 0.0, 0.0  # land exactly on the checked waypoint, at rest
        ts.append(t0 + times)
        qs.append(p)
        vs.append(v)
        as_.append(acc)
        t0 += n * SAMPLE_DT
    return _clamped(Samples(np.concatenate(ts), np.vstack(qs), np.vstack(vs), np.vstack(as_)))


def time_scalar(length: float, vmax: float, amax: float, jmax: float) -> tuple[np.ndarray, np.ndarray, np.ndarray,
                                                                               np.ndarray]:
    """Rest-to-rest profile s(t) from 0 to ``length``, sampled every 2 ms: t, s, s', s''."""
    if length <= 0:
        return np.zeros(1), np.zeros(1), np.zeros(1), np.zeros(1)
    traj = _rest_to_rest(np.zeros(1), np.array([length]), [vmax], [amax], [jmax])
    n = int(round(traj.duration / SAMPLE_DT))
    times = np.arange(0, n + 1) * SAMPLE_DT
    p, v, a = _evaluate(traj, 1, np.minimum(times, traj.duration))
    p[-1], v[-1], a[-1] = length, 0.0, 0.0
    v[np.abs(v) < RESIDUAL] = 0.0
    a[np.abs(a) < RESIDUAL] = 0.0
    return times, p[:, 0], v[:, 0], a[:, 0]


def _clamped(s: Samples) -> Samples:
    s.qd[np.abs(s.qd) < RESIDUAL] = 0.0
    s.qdd[np.abs(s.qdd) < RESIDUAL] = 0.0
    return s


def limit_violation(s: Samples, limits: Limits, q_min: np.ndarray, q_max: np.ndarray) -> str | None:
    """The first joint position/velocity/acceleration limit the samples break, in words, or None."""
    tol = 1e-9
    checks = (("position", s.q, q_min, q_max), ("velocity", s.qd, -limits.velocity, limits.velocity),
              ("acceleration", s.qdd, -limits.acceleration, limits.acceleration))
    for what, x, lo, hi in checks:
        bad = np.argwhere((x < lo - tol) | (x > hi + tol))
        if len(bad):
            i, k = bad[0]
            return f"joint {k + 1} {what} {x[i, k]:.4g} outside [{lo[k]:.4g}, {hi[k]:.4g}] at t={s.t[i]:.3f} s"
    return None
