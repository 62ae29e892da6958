"""``reports revalidate``: run the validators again on an archived run's recordings and confirm its verdicts.

The run is verified first (a tampered recording proves nothing). Each component type's validator must be the
model the run used: its sha256 is compared with the one recorded, and a step whose model differs is not compared
but reported. A verdict is the same when class, abstention (and its reason) agree and the calibrated confidence
agrees within ``tolerance``.
"""

from __future__ import annotations

import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..errors import InputError
from ..recording import Recording
from .archive import find_run, load_record
from .record import COCKPIT_COPY, VERDICT_OUTCOMES
from .safepath import UnsafePath, resolve_inside
from .verify import verify_archive


@dataclass
class Recheck:
    step_id: str
    attempt: int
    recorded: dict[str, Any]
    now: dict[str, Any]
    differences: list[str]

    @property
    def same(self) -> bool:
        return not self.differences


@dataclass
class RevalidateReport:
    run: str
    checks: list[Recheck] = field(default_factory=list)
    problems: list[str] = field(default_factory=list)  # what kept a comparison from being made
    notes: list[str] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return not self.problems and all(c.same for c in self.checks)


def revalidate_run(archive_dir: Path, ident: str, *, plugins: Any, model_dir: Path | None = None,
                   tolerance: float = 1e-6) -> RevalidateReport:
    run = find_run(archive_dir, ident)
    report = RevalidateReport(run.name)
    integrity = verify_archive(archive_dir, run.name)
    if not integrity.ok:
        report.problems += [f"not revalidated, the archived run does not verify: {p}" for p in integrity.problems]
        return report
    record = load_record(run)
    components = _components(run.path, plugins, report)
    models = {m["component_type"]: m for m in record.get("models", [])}
    validators: dict[str, Any] = {}
    with tempfile.TemporaryDirectory(prefix="arto-revalidate-") as tmp:
        for step in record.get("steps", []):
            for verdict in _verdicts(step):
                validator = _validator(step.get("component_type"), plugins, model_dir, models, validators, report,
                                       step["id"])
                if validator is None:
                    continue
                try:
                    rec = Recording.load(resolve_inside(run.path, verdict["recording"]))
                except (UnsafePath, OSError, ValueError) as exc:
                    report.problems.append(f"step {step['id']}: recording unreadable ({exc})")
                    continue
                v = validator.validate(rec, component=components.get(step.get("component")),
                                       expected_class=step.get("expected_class"), evidence_dir=Path(tmp))
                now = {"class_index": v.class_index, "confidence": v.confidence, "abstain_reason": v.abstain_reason}
                report.checks.append(Recheck(step["id"], verdict["attempt"], verdict["fields"], now,
                                             _differences(verdict["fields"], now, tolerance)))
    if not report.checks and not report.problems:
        report.notes.append("no step of this run has a validator verdict to compare")
    return report


def _verdicts(step: dict[str, Any]) -> list[dict[str, Any]]:
    """The final attempt and the earlier inconclusive ones, where a validator judged a recording."""
    out = []
    final = dict(step, attempt=step.get("attempt"), recording=(step.get("recording") or {}).get("file"))
    for a in [*(step.get("attempts") or []), final]:
        rec = a.get("recording")
        if a.get("outcome") in VERDICT_OUTCOMES and isinstance(rec, str):
            out.append({"attempt": a.get("attempt") or 0, "recording": rec,
                        "fields": {k: a.get(k) for k in ("class_index", "confidence", "abstain_reason")}})
    return out


def _validator(ctype, plugins, model_dir, models, cache, report, step_id):
    if ctype in cache:
        return cache[ctype]
    cache[ctype] = None
    ct = plugins.component_types.get(ctype) if ctype else None
    if ct is None:
        report.problems.append(f"step {step_id}: component type {ctype!r} is not installed; steps of it not compared")
        return None
    validator = plugins.validator_for(ct, model_dir)
    if validator is None:
        report.problems.append(f"no validator installed for component type {ctype}; its steps not compared")
        return None
    archived = (models.get(ctype) or {}).get("sha256")
    installed = (validator.info() or {}).get("sha256")
    if archived != installed:
        report.problems.append(f"model of {ctype} differs from the run's: archived sha256 {archived}, installed "
                               f"{installed}; its steps not compared")
        return None
    cache[ctype] = validator
    return validator


def _differences(then: dict[str, Any], now: dict[str, Any], tolerance: float) -> list[str]:
    out = []
    if then["class_index"] != now["class_index"]:
        out.append(f"class {then['class_index']} -> {now['class_index']}")
    if then["abstain_reason"] != now["abstain_reason"]:
        out.append(f"abstention {then['abstain_reason']!r} -> {now['abstain_reason']!r}")
    c0, c1 = then["confidence"], now["confidence"]
    if (c0 is None) != (c1 is None) or (c0 is not None and abs(float(c0) - float(c1)) > tolerance):
        out.append(f"confidence {c0} -> {c1}")
    return out


def _components(run_path: Path, plugins: Any, report: RevalidateReport) -> dict[str, Any]:
    """The cockpit's components from the run's archived copy of the cockpit file (validators may read them)."""
    from ..procedure.load import load_cockpit

    try:
        path = resolve_inside(run_path, COCKPIT_COPY)
    except UnsafePath:
        report.notes.append("the run has no archived cockpit file; validators get no component")
        return {}
    try:
        return load_cockpit(path, plugins.component_types).components
    except InputError as exc:
        report.notes.append(f"archived cockpit file does not load with the installed plugins ({exc.problems[0]}); "
                            "validators get no component")
        return {}
