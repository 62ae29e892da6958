"""``arto-exec``: run/check/plan/simulate/train/evaluate/validate/plugins/reports/schema.

User errors are one line each on stderr and exit code 2; bugs are tracebacks. Subsystems add their own
subcommands through a ``register(subparsers)`` function in their ``cli`` module (see ``SUBCOMMAND_MODULES``); each
handler takes the parsed arguments and returns the exit code.
"""

from __future__ import annotations

import argparse
import importlib
import json
import sys
from pathlib import Path
from typing import Sequence

from . import __version__
from .errors import InputError, InputProblem
from .plugins import PluginError, get_plugins
from .runinfo import EXIT_INPUT

SUBCOMMAND_MODULES = (
    "arto_exec.run_cli",  # run, check
    "arto_exec.planning.cli",  # plan
    "arto_exec.robot.sim.cli",  # simulate
    "arto_exec.learn.cli",  # train, evaluate, validate
    "arto_exec.report.cli",  # reports
)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="arto-exec",
        description="Run cockpit functional test procedures with a UR5e cobot and certify the result.",
    )
    parser.add_argument("--version", action="version", version=f"arto-exec {__version__}")
    parser.add_argument("--disable-plugin", action="append", default=[], metavar="NAME",
                        help="do not load this plugin (also ARTO_DISABLE_PLUGINS=a,b)")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True

    p = sub.add_parser("schema", help="print the JSON Schema of a procedure or cockpit file")
    p.add_argument("kind", choices=["procedure", "cockpit"])
    p.set_defaults(func=cmd_schema)

    p = sub.add_parser("plugins", help="list installed plugins, component types, actions, classes and faults")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_plugins)

    for modname in SUBCOMMAND_MODULES:
        try:
            module = importlib.import_module(modname)
        except ModuleNotFoundError as exc:
            if exc.name and modname.startswith(exc.name):
                continue  # that subsystem is not part of this build
            raise
        module.register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse already printed a one-line usage error
        return EXIT_INPUT if exc.code not in (0, None) else 0
    try:
        get_plugins(args.disable_plugin)
        return int(args.func(args) or 0)
    except InputError as exc:
        for problem in exc.problems:
            print(str(problem), file=sys.stderr)
        return EXIT_INPUT
    except PluginError as exc:
        print(f"arto-exec: plugin error: {exc}", file=sys.stderr)
        return EXIT_INPUT
    except KeyboardInterrupt:
        print("arto-exec: interrupted", file=sys.stderr)
        return 130


def cmd_schema(args: argparse.Namespace) -> int:
    from .procedure.load import full_schema

    print(json.dumps(full_schema(args.kind, get_plugins().component_types), indent=2))
    return 0


def cmd_plugins(args: argparse.Namespace) -> int:
    plugins = get_plugins().describe()
    if args.json:
        types = [ct for p in plugins for ct in p.get("component_types", [])]
        print(json.dumps({"plugins": [{k: v for k, v in p.items() if k != "component_types"} for p in plugins],
                          "component_types": types}, indent=2))
        return 0
    from rich.console import Console
    from rich.table import Table

    console = Console()
    table = Table(title="plugins")
    for col in ("name", "version", "hooks"):
        table.add_column(col)
    for p in plugins:
        table.add_row(p["name"], p["version"], ", ".join(h.removeprefix("arto_") for h in p["hooks"]))
    console.print(table)
    for p in plugins:
        for ct in p.get("component_types", []):
            t = Table(title=f"component type {ct['name']} ({p['name']})", show_header=True)
            t.add_column("what")
            t.add_column("details")
            t.add_row("actions", "\n".join(f"{a}: {d['description']}" for a, d in ct["actions"].items()))
            t.add_row("classes", "\n".join(f"{k}: {v}" for k, v in ct["classes"].items()))
            t.add_row("success", "\n".join(f"{a}: {v}" for a, v in ct["success"].items()))
            t.add_row("faults", "\n".join(f"{k} -> class {v}" if v >= 0 else f"{k} -> ERROR (robot level)"
                                          for k, v in ct["faults"].items()))
            console.print(t)
    return 0


def file_argument(path: str, what: str = "file") -> Path:
    """A path given on the command line that must exist; InputError otherwise."""
    p = Path(path)
    if not p.exists():
        raise InputError(InputProblem(path, 0, 0, "(file)", f"{what} not found"))
    return p


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
