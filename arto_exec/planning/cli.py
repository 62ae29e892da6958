"""``arto-exec plan PROCEDURE [--json]``: plan every step and print path length, duration, clearance, planning time."""

from __future__ import annotations

import argparse
import json
from typing import Any

JSON_KEYS = ("path_length_rad", "duration_s", "min_clearance_m", "planning_time_ms")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("plan", help="plan every step of a procedure (collision-free approach, entry, retract) and "
                                    "print path length, duration, minimum clearance and planning time per step")
    p.add_argument("procedure")
    p.add_argument("--json", action="store_true", help="a JSON list, one object per step")
    p.add_argument("--margin", type=float, default=None, metavar="M",
                   help="safety margin to the cockpit in metres (default 0.01)")
    p.set_defaults(func=cmd_plan)


def plan_rows(procedure: Any, figures: dict[str, dict[str, Any]]) -> list[dict[str, Any]]:
    return [{"id": s.id, **{k: figures[s.id][k] for k in JSON_KEYS}} for s in procedure.steps]


def cmd_plan(args: argparse.Namespace) -> int:
    from ..plugins import get_plugins
    from ..procedure.load import load_procedure
    from .collision import DEFAULT_MARGIN_M
    from .planner import Planner

    types = get_plugins().component_types
    proc = load_procedure(args.procedure, types)
    margin = DEFAULT_MARGIN_M if args.margin is None else args.margin
    figures = Planner(proc.cockpit, margin=margin, speed_factor=proc.speed_factor).preflight(proc, types)
    rows = plan_rows(proc, figures)
    if args.json:
        print(json.dumps(rows, indent=2))
        return 0
    from rich.console import Console
    from rich.table import Table

    table = Table(title=f"{proc.id}: {len(rows)} steps planned on {proc.cockpit.id} "
                        f"(speed factor {proc.speed_factor:g}, margin {margin * 1e3:g} mm)")
    for col in ("step", "component", "path [rad]", "duration [s]", "min clearance [mm]", "planning [ms]", "planner"):
        table.add_column(col, justify="left" if col in ("step", "component", "planner") else "right")
    for step, row in zip(proc.steps, rows):
        clearance = row["min_clearance_m"]
        table.add_row(step.id, step.component, f"{row['path_length_rad']:.3f}", f"{row['duration_s']:.2f}",
                      "-" if clearance is None else f"{clearance * 1e3:.1f}", f"{row['planning_time_ms']:.1f}",
                      "RRT-Connect" if figures[step.id].get("used_planner") else "straight")
    Console().print(table)
    return 0
