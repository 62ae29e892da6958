"""The simulator's per-cycle arithmetic, compiled (numba): force-mode control law, TCP twist tracking, forward
kinematics, Jacobian and log3 of the UR5e.

Why compiled: every simulated 2 ms cycle runs these once, and as Python (float by float, or numpy on 6-vectors,
where the call overhead is the cost) they took ~9 of the ~22 us a cycle costs; ``Arm.force_cycle`` (wrapper and
kernel) now takes 2.2 us, and most of that is the dispatcher unboxing the arguments (26 of them: 4.3 us), hence
the packed state. The
kinematic parameters are read from the planner's Pinocchio model (``arm.Arm``), and tests check the results
against Pinocchio's own ``forwardKinematics`` / ``computeFrameJacobian`` / ``log3``.

State lives in small float64 arrays owned by ``ForceMode`` and ``Arm`` (the index constants below); the
kernels update them in place. ``cache=True``: compiled once per machine into ``__pycache__``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

# ---- ForceMode scalar slots (fs) --------------------------------------------------------------------------------
FS_GAIN, FS_FAST_SHARE, FS_LAG, FS_LATENCY_LEFT, FS_SETTLED, FS_KF, FS_KT, FS_DAMPING, FS_GAIN_SCALING, \
    FS_NEED_REF, FS_DELAY_I, FS_FAST_S, FS_C_MIN, FS_C_SLOPE, FS_HOLD_GAIN = range(15)
FS_SIZE = 15
# ---- ForceMode vector rows (fv, 6 columns) ----------------------------------------------------------------------
FV_EST, FV_FAST, FV_V, FV_OFFSET, FV_WRENCH, FV_LIMITS, FV_SELECTION, FV_REF_ORIGIN = range(8)
FV_ROWS = 8
# ---- Arm: chain (kin, 7 x 12: per joint placement then the TCP frame, rotation row-major + translation), state
# rows (st, 13 x 6: tracked twist, damped Jacobian inverse, joint axis | origin), scalars (par) ---------------------
ST_TW, ST_JINV, ST_JOINTS = 0, 1, 7
ST_ROWS = 13
PAR_JINV_AGE, PAR_LAG_S, PAR_QD_LIMIT, PAR_LAMBDA2, PAR_REFRESH = range(5)
PAR_SIZE = 5
# ---- Arm output (out): TCP position, rotation vector (the UR pose), rotation (row-major) -------------------------
OUT_P, OUT_W, OUT_R = 0, 3, 6
OUT_SIZE = 15


@njit(cache=True)
def fk(q, kin, out, joints):
    """TCP pose of the chain of z-revolute joints (``kin``); joint axes and origins (base frame) into ``joints``
    (6 x 6) for the Jacobian; position, rotation vector and rotation into ``out``."""
    R00, R01, R02, R10, R11, R12, R20, R21, R22 = 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0
    px = py = pz = 0.0
    for i in range(7):
        a = kin[i]  # rotation a[0..8] row-major, translation a[9..11]
        # M = M * placement_i
        px, py, pz = (px + R00 * a[9] + R01 * a[10] + R02 * a[11], py + R10 * a[9] + R11 * a[10] + R12 * a[11],
                      pz + R20 * a[9] + R21 * a[10] + R22 * a[11])
        n00 = R00 * a[0] + R01 * a[3] + R02 * a[6]
        n01 = R00 * a[1] + R01 * a[4] + R02 * a[7]
        n02 = R00 * a[2] + R01 * a[5] + R02 * a[8]
        n10 = R10 * a[0] + R11 * a[3] + R12 * a[6]
        n11 = R10 * a[1] + R11 * a[4] + R12 * a[7]
        n12 = R10 * a[2] + R11 * a[5] + R12 * a[8]
        n20 = R20 * a[0] + R21 * a[3] + R22 * a[6]
        n21 = R20 * a[1] + R21 * a[4] + R22 * a[7]
        n22 = R20 * a[2] + R21 * a[5] + R22 * a[8]
        if i == 6:  # the TCP frame on the last joint
            R00, R01, R02, R10, R11, R12, R20, R21, R22 = n00, n01, n02, n10, n11, n12, n20, n21, n22
            break
        # ... * Rz(q_i): the z column (the joint axis) is unchanged
        c, s = math.cos(q[i]), math.sin(q[i])
        R00, R01, R02 = n00 * c + n01 * s, -n00 * s + n01 * c, n02
        R10, R11, R12 = n10 * c + n11 * s, -n10 * s + n11 * c, n12
        R20, R21, R22 = n20 * c + n21 * s, -n20 * s + n21 * c, n22
        j = joints[i]
        j[0], j[1], j[2], j[3], j[4], j[5] = R02, R12, R22, px, py, pz
    T = np.empty((3, 3))
    T[0, 0], T[0, 1], T[0, 2] = R00, R01, R02
    T[1, 0], T[1, 1], T[1, 2] = R10, R11, R12
    T[2, 0], T[2, 1], T[2, 2] = R20, R21, R22
    out[0], out[1], out[2] = px, py, pz
    for r in range(3):
        for k in range(3):
            out[OUT_R + 3 * r + k] = T[r, k]
    log3(T, out)


@njit(cache=True)
def log3(R, out):
    """Rotation vector of ``R`` (angle in [0, pi], as the UR reports it) into out[OUT_W:OUT_W + 3]; the branches
    follow Pinocchio's log3 (a series near 0, the diagonal near pi)."""
    tr = R[0, 0] + R[1, 1] + R[2, 2]
    cos_v = (tr - 1.0) / 2.0
    prec = 6.0554544523933395e-06  # eps^(1/3): where Pinocchio switches to its series
    ax, ay, az = 0.5 * (R[2, 1] - R[1, 2]), 0.5 * (R[0, 2] - R[2, 0]), 0.5 * (R[1, 0] - R[0, 1])
    if cos_v >= -1.0 + prec:
        if tr >= 3.0 - prec:
            theta = math.sqrt(2.0 * (1.0 - cos_v) + 1e-32)
        else:
            theta = math.acos(cos_v)
        if theta >= prec:
            t = theta / math.sin(theta)
        else:
            n2 = ax * ax + ay * ay + az * az
            t = 1.0 + n2 / 6.0 + n2 * n2 * 3.0 / 40.0
        out[OUT_W], out[OUT_W + 1], out[OUT_W + 2] = t * ax, t * ay, t * az
        return
    # near pi: the axis from the largest diagonal entry, its sign from the antisymmetric part
    eps = 2.220446049250313e-16
    best = 0
    vals = np.empty(3)
    for i in range(3):
        vals[i] = 2.0 * R[i, i] - tr + 1.0
    if vals[1] > vals[best]:
        best = 1
    if vals[2] > vals[best]:
        best = 2
    i0 = best
    i1 = (i0 + 1) % 3
    i2 = (i0 + 2) % 3
    s = math.sqrt(vals[i0] + eps + eps * eps) * (1.0 if R[i2, i1] >= R[i1, i2] else -1.0)
    axis = np.empty(3)
    axis[i0] = s / 2.0
    axis[i1] = (R[i1, i0] + R[i0, i1]) / (2.0 * s)
    axis[i2] = (R[i2, i0] + R[i0, i2]) / (2.0 * s)
    w = (R[i2, i1] - R[i1, i2]) / (2.0 * s)
    nrm = math.sqrt(axis[0] ** 2 + axis[1] ** 2 + axis[2] ** 2)
    angle = 2.0 * math.atan2(nrm, w)
    for k in range(3):
        out[OUT_W + k] = angle * axis[k] / nrm


@njit(cache=True)
def jacobian(joints, p, J):
    """Geometric Jacobian of the TCP at ``p`` (LOCAL_WORLD_ALIGNED: base-frame axes, about the TCP)."""
    for i in range(6):
        j = joints[i]
        zx, zy, zz = j[0], j[1], j[2]
        dx, dy, dz = p[0] - j[3], p[1] - j[4], p[2] - j[5]
        J[0, i] = zy * dz - zz * dy
        J[1, i] = zz * dx - zx * dz
        J[2, i] = zx * dy - zy * dx
        J[3, i], J[4, i], J[5, i] = zx, zy, zz


@njit(cache=True)
def dls_inverse(J, lam2, out):
    """J^T (J J^T + lam2 I)^-1 by a Cholesky factorisation of the (positive definite) damped matrix."""
    A = J @ J.T
    for i in range(6):
        A[i, i] += lam2
    L = np.zeros((6, 6))
    for i in range(6):
        for k in range(i + 1):
            s = A[i, k]
            for m in range(k):
                s -= L[i, m] * L[k, m]
            if i == k:
                L[i, i] = math.sqrt(s)
            else:
                L[i, k] = s / L[k, k]
    # solve A X = J column by column (X = A^-1 J), out = X^T
    for c in range(6):
        y = np.empty(6)
        for i in range(6):
            s = J[i, c]
            for m in range(i):
                s -= L[i, m] * y[m]
            y[i] = s / L[i, i]
        for i in range(5, -1, -1):
            s = y[i]
            for m in range(i + 1, 6):
                s -= L[m, i] * out[c, m]
            out[c, i] = s / L[i, i]


@njit(cache=True)
def integrate(q, qd, dt, qd_limit):
    """Scale the joint velocities down to the speed limit (the largest one decides) and step the joints."""
    peak = 0.0
    for i in range(6):
        a = abs(qd[i])
        if a > peak:
            peak = a
    peak /= qd_limit
    if peak > 1.0:
        for i in range(6):
            qd[i] /= peak
    for i in range(6):
        q[i] += qd[i] * dt


@njit(cache=True)
def arm_twist(q, qd, cmd, kin, st, out, par, dt):
    """The joints follow the commanded TCP twist ``cmd`` (first-order lag) through the damped inverse of the
    Jacobian (refreshed every ``par[PAR_REFRESH]`` cycles); then forward kinematics."""
    a = dt / (par[PAR_LAG_S] + dt)
    tw = st[ST_TW]
    for i in range(6):
        tw[i] += (cmd[i] - tw[i]) * a
    jinv = st[ST_JINV:ST_JINV + 6]
    joints = st[ST_JOINTS:ST_JOINTS + 6]
    if par[PAR_JINV_AGE] >= par[PAR_REFRESH]:
        J = np.empty((6, 6))
        jacobian(joints, out[OUT_P:OUT_P + 3], J)
        dls_inverse(J, par[PAR_LAMBDA2], jinv)
        par[PAR_JINV_AGE] = 0.0
    par[PAR_JINV_AGE] += 1.0
    for i in range(6):
        s = 0.0
        for k in range(6):
            s += jinv[i, k] * tw[k]
        qd[i] = s
    integrate(q, qd, dt, par[PAR_QD_LIMIT])
    fk(q, kin, out, joints)


@njit(cache=True)
def _admit(v, k, target, estimate, den, limit):
    """One compliant axis, one step of dv/dt = k (w_target - w_est) - C v (linearly implicit), speed-limited."""
    v = (v + k * (target + estimate)) / den
    lim = abs(limit)
    if v > lim:
        return lim
    if v < -lim:
        return -lim
    return v


@njit(cache=True)
def force_twist(fs, fv, fR, delay, w, p, dt, twist):
    """Commanded TCP twist (base frame) into ``twist`` from the wrench ``w`` measured ``len(delay) - 1`` cycles ago
    (see ``forcemode`` for the law and its calibration)."""
    quiet = True
    for i in range(6):
        if w[i] != 0.0:
            quiet = False
    n = delay.shape[0]
    di = int(fs[FS_DELAY_I])
    est = fv[FV_EST]
    fast = fv[FV_FAST]
    f = np.zeros(6)
    if quiet and fs[FS_SETTLED] != 0.0:
        for i in range(6):
            delay[di, i] = 0.0  # nothing touched for a while: the estimate has decayed to zero
    else:
        g = fs[FS_GAIN]
        off = fv[FV_OFFSET]
        for i in range(6):
            delay[di, i] = w[i] * g + off[i]
        old = (di + 1) % n  # the oldest entry of the ring
        a = dt / (fs[FS_LAG] + dt)
        af = dt / (fs[FS_FAST_S] + dt)
        sh = fs[FS_FAST_SHARE]
        peak = 0.0
        for i in range(6):
            d = delay[old, i]
            est[i] += (d - est[i]) * a
            fast[i] += (d - fast[i]) * af
            f[i] = sh * fast[i] + (1.0 - sh) * est[i]
            peak = max(peak, abs(est[i]), abs(fast[i]))
        settled = quiet and peak < 1e-6
        fs[FS_SETTLED] = 1.0 if settled else 0.0
        if settled:
            for i in range(6):
                est[i] = 0.0
                fast[i] = 0.0
    fs[FS_DELAY_I] = float((di + 1) % n)
    ro = fv[FV_REF_ORIGIN]
    dx, dy, dz = p[0] - ro[3], p[1] - ro[4], p[2] - ro[5]
    # task-frame coordinates of the TCP offset: R^T (p - o)
    lx = fR[0, 0] * dx + fR[1, 0] * dy + fR[2, 0] * dz
    ly = fR[0, 1] * dx + fR[1, 1] * dy + fR[2, 1] * dz
    lz = fR[0, 2] * dx + fR[1, 2] * dy + fR[2, 2] * dz
    if fs[FS_NEED_REF] != 0.0:  # the axes that turn non-compliant hold where they are now
        ro[0], ro[1], ro[2] = lx, ly, lz
        fs[FS_NEED_REF] = 0.0
    v = fv[FV_V]
    if fs[FS_LATENCY_LEFT] > 0.0:
        fs[FS_LATENCY_LEFT] -= dt
        for i in range(6):
            v[i] = 0.0
            twist[i] = 0.0
        return
    sel = fv[FV_SELECTION]
    wr = fv[FV_WRENCH]
    lim = fv[FV_LIMITS]
    den = 1.0 + dt * (fs[FS_C_MIN] + fs[FS_C_SLOPE] * fs[FS_DAMPING])
    # the applied wrench is minus the reaction the sensor reports (task-frame axes): w_target - w_est = wr + est
    kf = fs[FS_KF] * fs[FS_GAIN_SCALING] * dt
    local = (lx, ly, lz)
    for k in range(3):
        if sel[k] != 0.0:
            e = fR[0, k] * f[0] + fR[1, k] * f[1] + fR[2, k] * f[2]
            v[k] = _admit(v[k], kf, wr[k], e, den, lim[k])
        else:
            v[k] = fs[FS_HOLD_GAIN] * (ro[k] - local[k])
    if sel[3] != 0.0 or sel[4] != 0.0 or sel[5] != 0.0:
        # torque about the task origin: T + (p - o) x F
        tx = f[3] + dy * f[2] - dz * f[1]
        ty = f[4] + dz * f[0] - dx * f[2]
        tz = f[5] + dx * f[1] - dy * f[0]
        kt = fs[FS_KT] * fs[FS_GAIN_SCALING] * dt
        for k in range(3):
            if sel[3 + k] != 0.0:
                e = fR[0, k] * tx + fR[1, k] * ty + fR[2, k] * tz
                v[3 + k] = _admit(v[3 + k], kt, wr[3 + k], e, den, lim[3 + k])
            else:
                v[3 + k] = 0.0  # non-compliant rotation axes hold
    else:
        v[3] = v[4] = v[5] = 0.0
    for r in range(3):
        twist[r] = fR[r, 0] * v[0] + fR[r, 1] * v[1] + fR[r, 2] * v[2]
        twist[3 + r] = fR[r, 0] * v[3] + fR[r, 1] * v[4] + fR[r, 2] * v[5]


@njit(cache=True)
def force_cycle(fs, fv, fR, delay, w, q, qd, kin, st, out, par, dt):
    """One force-mode cycle: the control law on the wrench of the last cycle, then the arm follows its twist."""
    cmd = np.empty(6)
    force_twist(fs, fv, fR, delay, w, out[OUT_P:OUT_P + 3], dt, cmd)
    arm_twist(q, qd, cmd, kin, st, out, par, dt)


@njit(cache=True)
def sensor_read(block, i, mix, w, clip, out):
    """Reported wrench: the noise/offset row ``block[i]`` + mix @ w, clipped at the sensor's hard limits."""
    for k in range(6):
        s = block[i, k]
        for j in range(6):
            s += mix[k, j] * w[j]
        lim = clip[k]
        if s > lim:
            s = lim
        elif s < -lim:
            s = -lim
        out[k] = s
