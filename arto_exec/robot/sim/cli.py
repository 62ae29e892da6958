"""``arto-exec simulate``: labelled training recordings from the simulator."""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from ...errors import InputError, InputProblem


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("simulate", help="generate labelled simulated recordings of one component type",
                       description="Write DIR/<type>_<seed>_<i>.npz, each a simulated actuation with its label "
                                   "(what the simulated mechanism did), the parameters drawn and the seed.")
    p.add_argument("--component", required=True, metavar="TYPE", help="component type (see 'arto-exec plugins')")
    p.add_argument("--count", type=int, default=100, help="number of recordings (default 100)")
    p.add_argument("--seed", type=int, default=0, help="seed; the same seed gives the same bytes (default 0)")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder")
    p.add_argument("--balanced", action="store_true", help="aim at every class in turn (class-balanced set)")
    p.add_argument("--workers", type=int, default=None, help="worker processes (default: all cores)")
    p.set_defaults(func=cmd_simulate)


def _problem(field: str, message: str) -> InputProblem:
    return InputProblem("(command line)", 0, 0, field, message)


def cmd_simulate(args: argparse.Namespace) -> int:
    from ...plugins import get_plugins
    from .datagen import generate

    types = get_plugins().component_types
    problems = []
    ct = types.get(args.component)
    if ct is None:
        problems.append(_problem("--component", f"unknown component type {args.component!r}; installed: "
                                                f"{', '.join(sorted(types))}"))
    elif not hasattr(ct, "sim_scenario"):
        problems.append(_problem("--component", f"component type {args.component!r} has no simulated scenario"))
    if args.count < 1:
        problems.append(_problem("--count", f"must be at least 1, got {args.count}"))
    if args.seed < 0:
        problems.append(_problem("--seed", f"must be >= 0, got {args.seed}"))
    if args.workers is not None and args.workers < 1:
        problems.append(_problem("--workers", f"must be at least 1, got {args.workers}"))
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        problems.append(_problem("--out", f"{out} exists and is not a folder"))
    if problems:
        raise InputError(problems)
    t0 = time.perf_counter()
    paths = generate(args.component, args.count, args.seed, out, balanced=args.balanced, workers=args.workers)
    summary = {"component_type": args.component, "count": len(paths), "seed": args.seed, "out": str(out),
               "balanced": bool(args.balanced), "seconds": round(time.perf_counter() - t0, 2)}
    print(json.dumps(summary), file=sys.stdout)
    return 0
