"""Planning-time benchmark on the demo cockpit, side by side with OMPL's RRTConnect; prints JSON.

    .venv/bin/python benchmarks/planning.py [--repeats 3] [--seed 0] [--out FILE]

Cases: the approach to every component from the home pose, and from the pre-approach pose of every component (where
its retract ends) to every other one. Each approach is split by how its joint move was planned: the straight
segment was free, or RRT-Connect + shortcutting was needed. For the planner cases OMPL RRTConnect (the ``ompl``
wheel) plans the same start and goal with the same collision checker: the state validity is our broadphase check
and the motion validator is our full-resolution edge check, so only the planners differ. OMPL's path is
post-processed by its own simplifier, what a user of OMPL gets from ``SimpleSetup.simplifySolution`` (1 s budget);
its time includes that. Ours is ``paths.find_path`` as the planner runs it: the lazy search, shortcutting, then every
edge of the result checked at the full resolution (the planner checks the timed samples instead), with its
fallback to a fully checked search. Both path lengths are Euclidean joint-space lengths in rad (OMPL's
RealVectorStateSpace distance) of the final waypoint paths, before timing.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np
import yaml

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from arto_exec.planning import Planner  # noqa: E402
from arto_exec.planning.paths import RRT_STEP_RAD, EdgeChecker, find_path, path_length  # noqa: E402
from arto_exec.plugins import get_plugins  # noqa: E402
from arto_exec.procedure.load import load_cockpit  # noqa: E402

COCKPIT = REPO / "procedures" / "cockpits" / "a320_single_seat.yaml"
ANTI_SKID_FIX = [-0.25, 0.69, -0.04]  # the change the demo cockpit needs (see the planning report)


def stats(values: list[float]) -> dict[str, Any]:
    if not values:
        return {"n": 0}
    a = np.asarray(values, float)
    return {"n": len(a), "median": round(float(np.median(a)), 3), "p95": round(float(np.percentile(a, 95)), 3),
            "min": round(float(a.min()), 3), "max": round(float(a.max()), 3)}


def load_demo_cockpit(types) -> tuple[Any, dict[str, Any]]:
    """The demo cockpit; with the ANTI_SKID fix applied in a temporary copy if the file still needs it."""
    data = yaml.safe_load(COCKPIT.read_text())
    comp = next(c for c in data["components"] if c["id"] == "ANTI_SKID")
    if comp["position"] == ANTI_SKID_FIX:
        return load_cockpit(COCKPIT, types), {"applied": False}
    fix = {"applied": True, "component": "ANTI_SKID", "position_from": comp["position"], "position_to": ANTI_SKID_FIX}
    comp["position"] = ANTI_SKID_FIX
    tmp = Path(tempfile.mkdtemp()) / COCKPIT.name
    tmp.write_text(yaml.safe_dump(data, sort_keys=False))
    return load_cockpit(tmp, types), fix


def ompl_available() -> tuple[Any, str]:
    try:
        from ompl import base as ob, geometric as og, util as ou  # noqa: F401
    except Exception as exc:  # the wheel may be missing or fail to import on this platform
        return None, f"ompl import failed: {exc}"
    try:
        from importlib.metadata import version

        return (ob, og, ou), f"ompl {version('ompl')}"
    except Exception:
        return (ob, og, ou), "ompl (version unknown)"


def ompl_plan(mods, edges: EdgeChecker, qa: np.ndarray, qb: np.ndarray, lo: np.ndarray, hi: np.ndarray,
              seed: int, timeout_s: float = 10.0) -> dict[str, Any]:
    ob, og, ou = mods
    ou.setLogLevel(ou.LogLevel.LOG_NONE)
    if hasattr(ou.RNG, "setSeed"):
        try:
            ou.RNG.setSeed(seed + 1)
        except Exception:
            pass  # OMPL allows the seed to be set once per process
    space = ob.RealVectorStateSpace(6)
    bounds = ob.RealVectorBounds(6)
    for i in range(6):
        bounds.setLow(i, float(lo[i]))
        bounds.setHigh(i, float(hi[i]))
    space.setBounds(bounds)
    ss = og.SimpleSetup(space)
    checker = edges.checker

    def vec(state) -> np.ndarray:
        return np.array([state[i] for i in range(6)])

    ss.setStateValidityChecker(lambda s: not checker.collides(vec(s)))
    si = ss.getSpaceInformation()

    class SameEdges(ob.MotionValidator):
        def __init__(self, info) -> None:
            super().__init__(info)

        def checkMotion(self, s1, s2) -> bool:
            return edges.free(vec(s1), vec(s2))

    validator = SameEdges(si)
    si.setMotionValidator(validator)
    start, goal = space.allocState(), space.allocState()
    for i in range(6):
        start[i], goal[i] = float(qa[i]), float(qb[i])
    ss.setStartAndGoalStates(start, goal)
    planner = og.RRTConnect(si)
    planner.setRange(RRT_STEP_RAD)  # our extension step, in OMPL's (Euclidean) distance
    ss.setPlanner(planner)
    t0 = time.perf_counter()
    solved = ss.solve(timeout_s)
    t_solve = time.perf_counter() - t0
    if not solved or not ss.haveExactSolutionPath():
        return {"solved": False, "time_ms": t_solve * 1e3}
    raw = ss.getSolutionPath()
    raw_path = np.array([vec(raw.getState(k)) for k in range(raw.getStateCount())])
    t1 = time.perf_counter()
    ss.simplifySolution(1.0)
    t_simplify = time.perf_counter() - t1
    path = ss.getSolutionPath()
    final = np.array([vec(path.getState(k)) for k in range(path.getStateCount())])
    return {"solved": True, "time_ms": (t_solve + t_simplify) * 1e3, "solve_ms": t_solve * 1e3,
            "path_length_rad": path_length(final), "raw_path_length_rad": path_length(raw_path),
            "waypoints": len(final)}


def run(repeats: int, seed: int) -> dict[str, Any]:
    types = get_plugins().component_types
    cockpit, fix = load_demo_cockpit(types)
    planner = Planner(cockpit, seed=seed)
    states = cockpit.initial_states()
    specs = {}
    for comp in cockpit.components.values():
        ct = types[comp.type]
        specs[comp.id] = ct.approach(comp, next(iter(ct.actions)), {})
    # warm up: collision worlds, checkers and caches are built once per cockpit state
    comps = list(cockpit.components.values())
    starts = {"home": np.asarray(cockpit.home_q, float)}
    for comp in comps:
        plan = planner.plan_approach(cockpit.home_q, comp, states, specs[comp.id])
        starts[comp.id] = planner.plan_retract(plan.q_standoff, comp, states, specs[comp.id]).q[-1]

    cases = [(src, comp) for src in starts for comp in comps if src != comp.id]
    rows = []
    for src, comp in cases:
        move_ms, total_ms, move_cpu_ms = [], [], []
        plan = None
        for r in range(repeats):
            t0 = time.perf_counter()
            plan = planner.plan_approach(starts[src], comp, states, specs[comp.id], rng=seed)
            total_ms.append((time.perf_counter() - t0) * 1e3)
            move_ms.append(plan.move.planning_time_ms)
            c0 = time.process_time()  # the same move again (same seed, same result), in CPU time
            planner.move(starts[src], plan.q_pre, states, rng=seed)
            move_cpu_ms.append((time.process_time() - c0) * 1e3)
        rows.append({"from": src, "to": comp.id, "used_planner": plan.move.used_planner,
                     "move_ms": float(np.median(move_ms)), "move_cpu_ms": float(np.median(move_cpu_ms)),
                     "approach_ms": float(np.median(total_ms)),
                     "entry_ms": plan.entry.planning_time_ms, "move_path_length_rad": plan.move.path_length_rad,
                     "move_duration_s": plan.move.duration_s, "min_clearance_m": plan.move.min_clearance_m,
                     "q_start": starts[src], "q_pre": plan.q_pre, "checked_samples": plan.move.checked_samples,
                     "samples": len(plan.move.t)})
    free = [r for r in rows if not r["used_planner"]]
    planned = [r for r in rows if r["used_planner"]]

    mods, ompl_status = ompl_available()
    comparison = []
    world = planner.world(states)
    checker = world.checker()
    for r in planned:
        qa, qb = r["q_start"], r["q_pre"]
        lo, hi = planner.sampling_box(qa, qb)
        ours_ms, ours_len, ours_wp, fallback, ompl_ms, ompl_len, ompl_raw, ompl_wp = [], [], [], [], [], [], [], []
        for rep in range(repeats):
            rng = np.random.default_rng(seed + rep)
            t0 = time.perf_counter()
            path, _, search = find_path(world, checker, qa, qb, lo, hi, rng)
            ours_ms.append((time.perf_counter() - t0) * 1e3)
            ours_len.append(path_length(np.array(path)) if path is not None else float("nan"))
            ours_wp.append(len(path) if path is not None else 0)
            fallback.append(search.full is not None)
            if mods is not None:
                res = ompl_plan(mods, EdgeChecker(world, checker), qa, qb, lo, hi, seed + rep)
                ompl_ms.append(res["time_ms"])
                ompl_len.append(res.get("path_length_rad", float("nan")))
                ompl_raw.append(res.get("raw_path_length_rad", float("nan")))
                ompl_wp.append(res.get("waypoints", 0))
        entry = {"from": r["from"], "to": r["to"], "ours_ms": float(np.median(ours_ms)),
                 "ours_path_length_rad": float(np.nanmedian(ours_len)), "ours_waypoints": float(np.median(ours_wp)),
                 "ours_fallback_searches": int(np.sum(fallback))}
        if mods is not None:
            entry.update({"ompl_ms": float(np.median(ompl_ms)), "ompl_path_length_rad": float(np.nanmedian(ompl_len)),
                          "ompl_raw_path_length_rad": float(np.nanmedian(ompl_raw)),
                          "ompl_waypoints": float(np.median(ompl_wp)),
                          "time_ratio_ompl_over_ours": float(np.median(ompl_ms) / np.median(ours_ms)),
                          "length_ratio_ours_over_ompl": float(np.nanmedian(ours_len) / np.nanmedian(ompl_len))})
        comparison.append(entry)

    def summary(sel: list[dict]) -> dict[str, Any]:
        return {"move_planning_ms": stats([r["move_ms"] for r in sel]),
                "move_planning_cpu_ms": stats([r["move_cpu_ms"] for r in sel]),
                "approach_planning_ms": stats([r["approach_ms"] for r in sel]),
                "entry_line_ms": stats([r["entry_ms"] for r in sel]),
                "checked_samples": stats([r["checked_samples"] for r in sel]),
                "streamed_samples": stats([r["samples"] for r in sel])}

    out: dict[str, Any] = {
        "benchmark": "arto-exec planning",
        "cockpit": cockpit.id,
        "cockpit_fix": fix,
        "cases": len(rows),
        "repeats": repeats,
        "seed": seed,
        "speed_factor": planner.speed_factor,
        "margin_m": planner.margin,
        "cpu_count": os.cpu_count(),
        "load_average": list(os.getloadavg()) if hasattr(os, "getloadavg") else None,
        "definition": "move_planning_ms: the joint move to the pre-approach pose (path, Ruckig timing, 500 Hz "
                      "sampling, re-check of the samples, clearance), wall clock; move_planning_cpu_ms: the same "
                      "move planned again, CPU time of this process (less sensitive to other load on a shared "
                      "machine); approach_planning_ms: plan_approach as a whole (IK of every branch, move, entry "
                      "line)",
        "goals": {"free_straight_median_ms": 5.0, "planner_median_ms": 50.0},
        "free_straight": summary(free),
        "planner": summary(planned),
        "ompl": {"status": ompl_status,
                 "post_processing": "OMPL: SimpleSetup.simplifySolution(1.0 s), OMPL's PathSimplifier (vertex "
                                    "reduction, shortcuts, B-spline smoothing), in its time; ours: "
                                    "paths.find_path (shortcut: vertex skipping, random shortcuts, informed "
                                    "single-via draws, via points pulled taut; full-resolution check of the "
                                    "result), in its time",
                 "path_length_metric": "Euclidean joint-space length of the final waypoint path, rad",
                 "cases": comparison},
    }
    if comparison and mods is not None:
        out["ompl"]["summary"] = {
            "ours_ms": stats([c["ours_ms"] for c in comparison]),
            "ompl_ms": stats([c["ompl_ms"] for c in comparison]),
            "time_ratio_ompl_over_ours_median": round(float(np.median([c["time_ratio_ompl_over_ours"]
                                                                        for c in comparison])), 3),
            "length_ratio_ours_over_ompl_median": round(float(np.nanmedian([c["length_ratio_ours_over_ompl"]
                                                                            for c in comparison])), 3),
            "length_ratio_ours_over_ompl_mean": round(float(np.nanmean([c["length_ratio_ours_over_ompl"]
                                                                        for c in comparison])), 3),
            "ours_waypoints_mean": round(float(np.mean([c["ours_waypoints"] for c in comparison])), 2),
            "ompl_waypoints_mean": round(float(np.mean([c["ompl_waypoints"] for c in comparison])), 2),
            "ours_fallback_searches": int(sum(c["ours_fallback_searches"] for c in comparison)),
        }
    out["goals_met"] = {
        "free_straight": bool(free) and out["free_straight"]["move_planning_ms"]["median"] <= 5.0,
        "planner": (not planned) or out["planner"]["move_planning_ms"]["median"] <= 50.0,
    }
    out["planner_cases"] = [{k: r[k] for k in ("from", "to", "move_ms", "move_path_length_rad", "move_duration_s")}
                            for r in planned]
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default=None, help="also write the JSON to this file")
    args = ap.parse_args()
    result = run(args.repeats, args.seed)
    text = json.dumps(result, indent=2, default=float)
    print(text)
    if args.out:
        Path(args.out).write_text(text + "\n")
    sys.stdout.flush()
    os._exit(0)  # skip interpreter teardown: the ompl wheel's nanobind objects report leaks at exit


if __name__ == "__main__":
    main()
