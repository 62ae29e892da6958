"""The hooks of arto-exec (prefix ``arto_``). Every built-in feature is a plugin implementing these.

A plugin is a module or object with functions marked ``@arto_exec.hookimpl``, registered through the entry-point
group ``arto_exec`` (see ``arto_exec.plugins``). Implementations whose name starts with ``arto_`` but matches no
spec here are rejected at start-up, so a misspelled hook never silently does nothing.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Callable

import pluggy

if TYPE_CHECKING:  # pragma: no cover
    from .components import ComponentType
    from .procedure.model import Step
    from .runinfo import RunInfo, StepResult

hookspec = pluggy.HookspecMarker("arto_exec")


# ---- extension points --------------------------------------------------------------------------------------------
@hookspec
def arto_component_types() -> list["ComponentType"]:
    """Return the component types this plugin provides.

    Each item is a ``arto_exec.components.ComponentType`` (or has the same attributes): its ``name`` is what the
    cockpit file's ``type`` field refers to. Two plugins providing the same name is an error at start-up.
    All results are collected.
    """


@hookspec
def arto_robot_backends() -> dict[str, Callable[..., Any]]:
    """Return robot backends by URL scheme, e.g. ``{"sim": make_sim}`` for ``--robot sim``.

    Each factory is called as ``factory(url, cockpit=..., seed=..., faults=..., station=...)`` and returns an object
    implementing ``arto_exec.robot.protocol.Robot``. All results are collected; a scheme claimed twice is an error.
    """


@hookspec
def arto_report_writers() -> list[Any]:
    """Return report writers: objects with ``name``, ``suffix`` and ``write(record: dict, run_dir: Path) -> Path``.

    The archive calls every writer when a run is compiled. All results are collected.
    """


@hookspec(firstresult=True)
def arto_validator(component_type: "ComponentType", model_dir: Any) -> Any:
    """Return the validator for a component type, or None to let the next plugin decide.

    A validator has ``validate(recording, *, component, expected_class, evidence_dir) -> arto_exec.runinfo.Verdict``
    and ``info()`` (provenance for the report: type, version, sha256, metrics, thresholds). It must abstain
    (``Verdict.abstain_reason`` set) rather than guess. The first non-None result is used.
    """


# ---- run lifecycle events (progress displays, loggers, dashboards) ------------------------------------------------
@hookspec
def arto_run_started(run: "RunInfo") -> None:
    """A run begins: the procedure is checked and planned, the robot is connected and about to move."""


@hookspec
def arto_step_started(run: "RunInfo", step: "Step", attempt: int) -> None:
    """A step (attempt counted from 1) is about to approach its component."""


@hookspec
def arto_step_finished(run: "RunInfo", step: "Step", result: "StepResult") -> None:
    """A step has its final outcome (PASS, FAIL, INCONCLUSIVE, ERROR or SKIPPED)."""


@hookspec
def arto_run_finished(run: "RunInfo", results: list["StepResult"], exit_code: int) -> None:
    """The run is over (completed, aborted by a fault or by Ctrl-C) and its report is about to be compiled."""
