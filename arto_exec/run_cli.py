"""``arto-exec check`` and ``arto-exec run``: everything before the robot moves, then the run itself."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from rich.console import Console

from .errors import InputError, InputProblem
from .plugins import Plugins, get_plugins
from .procedure.load import load_cockpit, load_procedure
from .procedure.yamlsource import load_yaml
from .procedure.model import Procedure
from .runinfo import EXIT_ERROR

DEFAULT_ARCHIVE = Path("reports")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("check", help="check a procedure (or a cockpit file) without moving anything: schema, "
                                     "references, ranges, forces, state sequence, reachability")
    p.add_argument("procedure")
    p.add_argument("--no-plan", action="store_true", help="skip the reachability/collision preflight")
    p.set_defaults(func=cmd_check)

    p = sub.add_parser("run", help="run a procedure on the simulator (default) or a real UR5e")
    p.add_argument("procedure")
    p.add_argument("--robot", default="sim", help="sim (default) or ur://HOST[?station=FILE]")
    p.add_argument("--seed", type=int, default=0, help="seed of the simulated run (default 0)")
    p.add_argument("--fault", action="append", default=[], metavar="STEP_ID=FAULT",
                   help="inject a physical fault from the component type's catalog (simulator only)")
    p.add_argument("--archive", default=str(DEFAULT_ARCHIVE), help="report archive folder (default reports/)")
    p.add_argument("--operator", default="", help="name of the operator, for the report")
    p.add_argument("--models", default=None, help="folder of validator models (default: the shipped models/)")
    p.add_argument("--sign-key", default=None, help="Ed25519 private key (PEM) to sign the archived manifest")
    p.add_argument("--quiet", action="store_true", help="no live progress")
    p.set_defaults(func=cmd_run)


def load_checked(path: str, plugins: Plugins, *, plan: bool = True) -> tuple[Procedure, dict[str, Any]]:
    proc = load_procedure(path, plugins.component_types)
    figures: dict[str, Any] = {}
    if plan:
        from .planning import Planner

        figures = Planner(proc.cockpit, speed_factor=proc.speed_factor).preflight(proc, plugins.component_types)
    return proc, figures


def cmd_check(args: argparse.Namespace) -> int:
    plugins = get_plugins()
    if _is_cockpit(Path(args.procedure)):
        cockpit = load_cockpit(args.procedure, plugins.component_types)
        print(f"{args.procedure}: OK — cockpit {cockpit.id} with {len(cockpit.components)} components")
        return 0
    proc, figures = load_checked(args.procedure, plugins, plan=not args.no_plan)
    reach = f", all {len(figures)} approaches planned collision-free" if figures else ""
    print(f"{args.procedure}: OK — {len(proc.steps)} steps on {proc.cockpit.id}{reach}")
    return 0


def _is_cockpit(path: Path) -> bool:
    """A cockpit file has components and no steps; anything else is checked as a procedure."""
    try:
        doc = load_yaml(path)
    except InputError:
        return False
    return isinstance(doc.data, dict) and "components" in doc.data and "steps" not in doc.data


def parse_faults(specs: list[str], proc: Procedure, plugins: Plugins) -> dict[str, str]:
    faults: dict[str, str] = {}
    for spec in specs:
        step_id, sep, fault = spec.partition("=")
        if not sep or not step_id or not fault:
            raise InputError(InputProblem("--fault", 0, 0, spec, "expected STEP_ID=FAULT"))
        try:
            step = proc.step(step_id)
        except KeyError:
            raise InputError(InputProblem("--fault", 0, 0, spec, f"no step '{step_id}' in {proc.id}")) from None
        ct = plugins.component_types[proc.cockpit.components[step.component].type]
        if fault not in ct.faults:
            raise InputError(InputProblem("--fault", 0, 0, spec, f"a {ct.name} has no fault '{fault}' "
                                          f"(catalog: {', '.join(sorted(ct.faults))})"))
        faults[step_id] = fault
    return faults


def make_robot(url: str, proc: Procedure, plugins: Plugins, *, seed: int, faults: dict[str, str]) -> Any:
    scheme = url.split("://", 1)[0] if "://" in url else url
    factory = plugins.backends.get(scheme)
    if factory is None:
        raise InputError(InputProblem("--robot", 0, 0, url, f"unknown robot backend '{scheme}' "
                                      f"(installed: {', '.join(sorted(plugins.backends))})"))
    if scheme != "sim" and faults:
        raise InputError(InputProblem("--fault", 0, 0, ",".join(faults), "fault injection is refused on a real robot"))
    # Step faults are injected by the sequencer, step by step (robot.set_fault), not at construction.
    return factory(url, cockpit=proc.cockpit, seed=seed, faults=None, station=None)


def speed_factor(proc: Procedure, robot: Any) -> float:
    """The procedure's speed factor, never above what the station allows (a real robot refuses faster steps)."""
    station = getattr(robot, "station", None)
    cap = getattr(station, "speed_factor", None) if station is not None else None
    return proc.speed_factor if cap is None else min(proc.speed_factor, cap)


def cmd_run(args: argparse.Namespace) -> int:
    from .planning import Planner
    from .progress import ProgressDisplay, results_table
    from .sequencer import Sequencer, work_dir_for

    plugins = get_plugins()
    proc, _ = load_checked(args.procedure, plugins)
    faults = parse_faults(args.fault, proc, plugins)
    robot = make_robot(args.robot, proc, plugins, seed=args.seed, faults=faults)
    archive = Path(args.archive)
    display = None
    if not args.quiet:
        display = ProgressDisplay()
        plugins.pm.register(display, name="arto_exec.progress")
    try:
        seq = Sequencer(procedure=proc, robot=robot, plugins=plugins,
                        planner=Planner(proc.cockpit, speed_factor=speed_factor(proc, robot)),
                        work_dir=Path("."), seed=args.seed if robot.backend == "sim" else None, faults=faults,
                        operator=args.operator, model_dir=Path(args.models) if args.models else None)
        seq.work_dir = work_dir_for(archive, seq.run_id)
        outcome = seq.run()
    finally:
        if display is not None:
            plugins.pm.unregister(name="arto_exec.progress")
    console = Console(width=None if sys.stdout.isatty() else 160)
    console.print(results_table(outcome.results, f"{proc.id}: {proc.title}"))
    try:
        from .report import compile_run
    except ImportError:
        console.print(f"run log and recordings: {outcome.work_dir}")
        return outcome.exit_code
    try:
        final = compile_run(outcome.work_dir, archive, plugins=plugins,
                            signing_key=Path(args.sign_key) if args.sign_key else None)
    except Exception as exc:  # the run happened; its log and recordings stay in the working folder
        print(f"arto-exec: report compilation failed ({exc}); run log and recordings kept in {outcome.work_dir}",
              file=sys.stderr)
        return EXIT_ERROR
    console.print(f"report: {final}")
    return outcome.exit_code
