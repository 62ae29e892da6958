"""Typed objects passed to hooks and written to the run log: outcomes, verdicts, step results, run info."""

from __future__ import annotations

import enum
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any


class Outcome(str, enum.Enum):
    PASS = "PASS"
    FAIL = "FAIL"  # the validator says the action did not have the expected effect
    INCONCLUSIVE = "INCONCLUSIVE"  # the validator abstains (low confidence, out of distribution, no model)
    ERROR = "ERROR"  # robot or software fault; the robot was stopped
    SKIPPED = "SKIPPED"


@dataclass
class Verdict:
    """A validator's answer for one recording."""

    class_index: int | None  # None when abstaining without a usable prediction
    class_label: str
    confidence: float  # calibrated probability of ``class_index``
    abstain_reason: str | None = None  # set => INCONCLUSIVE
    probabilities: list[float] = field(default_factory=list)
    evidence: dict[str, Any] = field(default_factory=dict)  # e.g. {"figure": path, "gradcam": "max", ...}
    model: dict[str, Any] = field(default_factory=dict)  # provenance: type, version, sha256


@dataclass
class StepResult:
    step_id: str
    outcome: Outcome
    component: str
    action: str
    requirement: str | None = None
    attempt: int = 1
    class_index: int | None = None
    class_label: str | None = None
    expected_class: int | None = None
    confidence: float | None = None
    cause: str | None = None  # in words: why FAIL / INCONCLUSIVE / ERROR / SKIPPED
    abstain_reason: str | None = None
    recording: str | None = None  # path relative to the run folder
    recording_sha256: str | None = None
    evidence: dict[str, Any] = field(default_factory=dict)
    planning: dict[str, Any] = field(default_factory=dict)
    timings: dict[str, float] = field(default_factory=dict)
    state_before: Any = None
    state_after: Any = None
    attempts: list[dict[str, Any]] = field(default_factory=list)  # earlier INCONCLUSIVE attempts

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["outcome"] = self.outcome.value
        return d


@dataclass
class RunInfo:
    run_id: str
    procedure_id: str
    procedure_title: str
    procedure_file: str
    backend: str
    work_dir: Path
    seed: int | None
    operator: str
    step_count: int
    started: str = ""
    extra: dict[str, Any] = field(default_factory=dict)


EXIT_OK = 0
EXIT_FAIL = 1
EXIT_INPUT = 2
EXIT_ERROR = 3


def exit_code_for(outcomes: list[Outcome], aborted: bool = False) -> int:
    if aborted or Outcome.ERROR in outcomes:
        return EXIT_ERROR
    if any(o in (Outcome.FAIL, Outcome.INCONCLUSIVE) for o in outcomes):
        return EXIT_FAIL
    if any(o is Outcome.SKIPPED for o in outcomes):
        return EXIT_ERROR  # something did not run, and not because of a FAIL: treat as aborted
    return EXIT_OK


def program_failure(rec: Any, *, negative_test: bool = False) -> str | None:
    """What the actuation program says went wrong by its own sensors (gripper object detection, TCP travel), if
    anything, from its notes (``program`` in run recordings, ``notes`` in simulated ones):

    - ``notes["untested"]``: nothing was actuated at all (a grasp on nothing, no contact): no verdict can pass.
    - ``notes["failure"]``: the action did not have its commanded effect. This vetoes the PASS of a commanded
      success, not that of a negative test (``expect: failure``), which the same observation supports.
    """
    if rec is None:
        return None
    notes = rec.meta.get("program") or rec.meta.get("notes") or {}
    return notes.get("untested") or (None if negative_test else notes.get("failure")) or None
