"""Host CPU time the ur backend adds to each 500 Hz cycle (its checks and bookkeeping), measured on the ur_rtde fakes.

The same cycle (initPeriod, servoJ, kickWatchdog, waitPeriod, the state getters) is timed once through ``URRobot``
and once as bare calls on the fake interfaces; the difference is what arto-exec spends of the 2 ms budget on top of
ur_rtde itself. Prints JSON.  Run: .venv/bin/python benchmarks/ur_cycle_overhead.py
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from fakes.cell import HOST, cockpit, smooth_move, station  # noqa: E402
from fakes.rtde import FakeUR  # noqa: E402

from arto_exec.robot.ur import URRobot  # noqa: E402

N = 3000


def through_backend(q_path) -> float:
    cp = cockpit()
    fake = FakeUR(cp.home_q, tcp_offset_m=cp.tcp_offset_m)
    robot = URRobot(HOST, station=station(), rtde_factory=fake.factory(), clock=fake.clock, keepalive=False)
    robot.connect()
    t = time.perf_counter()
    for q in q_path:
        t0 = robot.init_period()
        robot.servo_j(q)
        robot.wait_period(t0)
        robot.state()
    return (time.perf_counter() - t) / len(q_path)


def bare(q_path) -> float:
    cp = cockpit()
    fake = FakeUR(cp.home_q, tcp_offset_m=cp.tcp_offset_m)
    f = fake.factory()
    r, c = f.receive(HOST, 500.0), f.control(HOST, 500.0)
    t = time.perf_counter()
    for q in q_path:
        t0 = c.initPeriod()
        c.servoJ(list(q), 0.0, 0.0, 0.002, 0.1, 300.0)
        c.kickWatchdog()
        c.waitPeriod(t0)
        r.isConnected(), c.isConnected(), r.getTimestamp(), r.getActualQ(), r.getActualQd(), r.getActualTCPPose()
        r.getActualTCPForce(), r.getSafetyMode(), c.isProgramRunning(), r.getRuntimeState()
    return (time.perf_counter() - t) / len(q_path)


def main() -> None:
    q_path = smooth_move(cockpit().home_q, np.array([0.3, -0.2, 0.2, 0.0, 0.0, 0.1]), n=N)
    runs = [(through_backend(q_path), bare(q_path)) for _ in range(3)]
    backend, raw = min(r[0] for r in runs), min(r[1] for r in runs)
    print(json.dumps({
        "cycles": N,
        "per_cycle_through_backend_us": round(backend * 1e6, 1),
        "per_cycle_bare_fake_us": round(raw * 1e6, 1),
        "backend_overhead_us": round((backend - raw) * 1e6, 1),
        "share_of_2ms_budget": round((backend - raw) / 0.002, 4),
    }, indent=2))


if __name__ == "__main__":
    main()
