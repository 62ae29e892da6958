"""Errors a user can cause, reported as one line each: ``file:line:column: field: what is wrong``."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class InputProblem:
    file: str
    line: int  # 1-based; 0 when unknown
    column: int  # 1-based; 0 when unknown
    field: str  # dotted path of the offending field, e.g. "steps[2].args.detents"
    message: str

    def __str__(self) -> str:
        return f"{self.file}:{self.line}:{self.column}: {self.field}: {self.message}"


class InputError(Exception):
    """Invalid input (procedure, cockpit, station, CLI argument): exit code 2, nothing moves."""

    def __init__(self, problems: list[InputProblem] | InputProblem | str):
        if isinstance(problems, (InputProblem, str)):
            problems = [problems]
        self.problems = list(problems)
        super().__init__("\n".join(str(p) for p in self.problems))


class RobotFault(Exception):
    """A fault of the robot or the run (protective stop, lost connection, saturation, NaN): the step is ERROR."""

    def __init__(self, reason: str, *, code: str = "robot_fault"):
        self.reason = reason
        self.code = code
        super().__init__(reason)


class PlanningError(Exception):
    """No safe motion exists to a component (no IK, joint limit, collision with a named body)."""

    def __init__(self, reason: str, *, code: str = "planning"):
        self.reason = reason
        self.code = code
        super().__init__(reason)
