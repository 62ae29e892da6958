"""Live progress in the terminal: a lifecycle-hook plugin, registered by ``arto-exec run``."""

from __future__ import annotations

from typing import Any

from rich.console import Console
from rich.table import Table

from .plugins import hookimpl
from .runinfo import Outcome

STYLE = {
    Outcome.PASS: "bold green",
    Outcome.FAIL: "bold red",
    Outcome.INCONCLUSIVE: "bold yellow",
    Outcome.ERROR: "bold magenta",
    Outcome.SKIPPED: "dim",
}


class ProgressDisplay:
    def __init__(self, console: Console | None = None) -> None:
        self.console = console or Console(stderr=True)
        self.total = 0
        self.done = 0

    @hookimpl
    def arto_run_started(self, run: Any) -> None:
        self.total = run.step_count
        self.console.print(f"[bold]{run.procedure_id}[/bold] — {run.procedure_title}  "
                           f"(backend {run.backend}, seed {run.seed}, run {run.run_id})")

    @hookimpl
    def arto_step_started(self, run: Any, step: Any, attempt: int) -> None:
        again = f" (attempt {attempt})" if attempt > 1 else ""
        self.console.print(f"  [{self.done + 1}/{self.total}] {step.id}: {step.action} {step.component}"
                           f" {_args(step.args)}{again} ...")

    @hookimpl
    def arto_step_finished(self, run: Any, step: Any, result: Any) -> None:
        self.done += 1
        conf = f" p={result.confidence:.3f}" if result.class_index is not None and result.confidence is not None else ""
        cause = f" — {result.cause}" if result.cause and result.outcome is not Outcome.PASS else ""
        self.console.print(f"      [{STYLE[result.outcome]}]{result.outcome.value}[/]{conf}{cause}")


def results_table(results: list[Any], title: str) -> Table:
    table = Table(title=title)
    for col in ("step", "component", "action", "outcome", "class", "confidence", "cause", "robot time"):
        table.add_column(col)
    for r in results:
        robot_s = r.timings.get("approach_robot_s", 0.0) + r.timings.get("actuation_robot_s", 0.0)
        table.add_row(
            r.step_id, r.component, r.action, f"[{STYLE[r.outcome]}]{r.outcome.value}[/]",
            "" if r.class_index is None else f"{r.class_index}: {r.class_label or ''}",
            "" if r.confidence is None or r.class_index is None else f"{r.confidence:.3f}",
            (r.cause or "") if r.outcome is not Outcome.PASS else "",
            f"{robot_s:.1f} s" if robot_s else "",
        )
    return table


def _args(args: dict) -> str:
    return " ".join(f"{k}={v}" for k, v in args.items())
