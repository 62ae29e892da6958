"""Speed of the simulator, printed as JSON (not a test: timings depend on the machine and its load).

  .venv/bin/python benchmarks/simulator.py                 # actions per type + 1000 button recordings, 2 workers
  .venv/bin/python benchmarks/simulator.py --count 200 --types button knob

Figures: ``realtime_factor`` = recorded robot time / wall time of one action on one core (goal >= 100; median of
``--repeat`` timings, their range beside it; the load average is printed: the 2 cores are shared), with the
safety supervisor checking every cycle as in a run; ``physics_us_per_cycle`` = one
``wait_period`` + ``state`` with nothing recorded; ``generate`` = wall seconds for ``--count`` recordings of the
first type with ``--workers`` processes (goal: 1000 in < 60 s on the 2-core machine).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import tempfile
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

from arto_exec.plugins import get_plugins  # noqa: E402
from arto_exec.robot.sim import datagen  # noqa: E402
from arto_exec.robot.sim.robot import SimRobot  # noqa: E402


def action_speed(type_name: str, n: int, repeat: int = 1) -> dict:
    """``n`` actions of the type, timed ``repeat`` times over (the machine is shared: the median is reported)."""
    ct = get_plugins().component_types[type_name]
    walls = []
    for _ in range(repeat):
        samples, wall, robot_time = 0, 0.0, 0.0
        for i in range(n):
            rng = np.random.default_rng(1000 + i)
            fault, intent = datagen.pick_intent(ct, rng, True, i)
            scene = datagen.make_scene(ct, rng, fault=fault, intent_class=intent)
            robot = SimRobot([scene.component], scene.q, rng=np.random.default_rng(i), tool=scene.tool)
            t0 = time.perf_counter()
            rec = datagen.run_scene(ct, scene, robot)
            wall += time.perf_counter() - t0
            samples += len(rec)
            robot_time += float(rec.t[-1] - rec.t[0]) if len(rec) > 1 else 0.0
        walls.append(wall)
    wall = statistics.median(walls)
    return {"actions": n, "samples": samples, "wall_s": round(wall, 3), "us_per_sample": round(wall / samples * 1e6, 1),
            "realtime_factor": round(robot_time / wall, 1),
            "realtime_factor_range": [round(robot_time / max(walls), 1), round(robot_time / min(walls), 1)]}


def physics_speed(cycles: int = 5000) -> float:
    ct = get_plugins().component_types["button"]
    scene = datagen.make_scene(ct, np.random.default_rng(0), fault=None, intent_class=1)
    robot = SimRobot([scene.component], scene.q, rng=np.random.default_rng(1), tool=scene.tool)
    frame, sel, w, lim = [0.0] * 6, [0, 0, 1, 0, 0, 0], [0, 0, 0, 0, 0, 0], [0.01, 0.01, 0.05, 0.1, 0.1, 0.1]
    t0 = time.perf_counter()
    for _ in range(cycles):
        robot.force_mode(frame, sel, w, 2, lim)
        robot.wait_period(robot.init_period())
        robot.state()
    return (time.perf_counter() - t0) / cycles * 1e6


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--types", nargs="*", default=["button", "switch", "knob", "flap", "ldg", "speedbrake"])
    ap.add_argument("--actions", type=int, default=12, help="actions per type for the real-time factor")
    ap.add_argument("--count", type=int, default=1000, help="recordings generated for the first type (0: skip)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--repeat", type=int, default=3, help="timings per figure; the median is reported")
    args = ap.parse_args()
    out: dict = {"cpu_count": os.cpu_count(), "load_average_before": [round(v, 2) for v in os.getloadavg()],
                 "physics_us_per_cycle": round(statistics.median(physics_speed() for _ in range(args.repeat)), 1),
                 "actions": {}}
    for t in args.types:
        out["actions"][t] = action_speed(t, args.actions, args.repeat)
    if args.count:
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            datagen.generate(args.types[0], args.count, 0, tmp, balanced=True, workers=args.workers)
            out["generate"] = {"type": args.types[0], "count": args.count, "workers": args.workers,
                               "wall_s": round(time.perf_counter() - t0, 2)}
    out["load_average_after"] = [round(v, 2) for v in os.getloadavg()]
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
