"""The test record, built from a run's working folder (``runlog.jsonl``, ``recordings/``, ``evidence/``).

The run log is the only source of truth: a run that died before ``run_finished`` still gives a record, marked
incomplete, whose steps without a result are ERROR (started) or SKIPPED (never started). Every file the log names
is resolved inside the working folder and hashed again; what does not match is listed in ``problems``.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path
from typing import Any

from .. import __version__
from ..recording import sha256_file
from ..runinfo import Outcome, exit_code_for
from ..runlog import RUNLOG_NAME, utc_now
from .record_schema import SCHEMA_VERSION, STEP_OUTCOMES, check_record
from .safepath import UnsafePath, relative_inside, resolve_inside

PROCEDURE_COPY = "inputs/procedure.yaml"
COCKPIT_COPY = "inputs/cockpit.yaml"
EVIDENCE_DIR = "evidence"
VERDICT_OUTCOMES = ("PASS", "FAIL", "INCONCLUSIVE")  # outcomes a validator's verdict decided

# Worst first: a requirement is only verified when every step of it passed; a definite FAIL outranks a test that
# could not be made.
_SEVERITY = ["FAIL", "ERROR", "INCONCLUSIVE", "SKIPPED", "PASS"]


@dataclass
class RecordBuild:
    record: dict[str, Any]
    inputs: dict[str, Path] = field(default_factory=dict)  # archive name -> source file (procedure, cockpit)


def read_events(path: Path) -> tuple[list[dict[str, Any]], list[str]]:
    """The events of a run log and the problems met reading it (a torn last line, an unreadable line)."""
    events: list[dict[str, Any]] = []
    problems: list[str] = []
    lines = Path(path).read_bytes().split(b"\n")
    for no, raw in enumerate(lines, 1):
        if not raw.strip():
            continue
        try:
            event = json.loads(raw)
        except (json.JSONDecodeError, UnicodeDecodeError):
            last = all(not rest.strip() for rest in lines[no:])
            problems.append(f"{RUNLOG_NAME}:{no}: torn last line (the process died while writing it)" if last
                            else f"{RUNLOG_NAME}:{no}: unreadable line skipped")
            continue
        if not isinstance(event, dict) or not isinstance(event.get("event"), str):
            problems.append(f"{RUNLOG_NAME}:{no}: not an event object, skipped")
            continue
        events.append(event)
    return events, problems


def build_record(work_dir: Path) -> RecordBuild:
    work_dir = Path(work_dir)
    events, problems = read_events(work_dir / RUNLOG_NAME)
    first = {}
    for e in events:
        first.setdefault(e["event"], e)
    started_ev = first.get("run_started")
    finished_ev = first.get("run_finished")
    if started_ev is None:
        problems.append("the run log has no run_started event")
        started_ev = {}
    proc = _obj(started_ev.get("procedure"))
    cockpit = _obj(started_ev.get("cockpit"))
    build = RecordBuild(record={})
    inputs = {"procedure": _copy_input(proc, PROCEDURE_COPY, "procedure", build, problems),
              "cockpit": _copy_input(cockpit, COCKPIT_COPY, "cockpit", build, problems)}
    cockpit_types = _component_types(build.inputs.get(COCKPIT_COPY))

    models = [{**_obj(e.get("model")), "component_type": str(e.get("component_type", ""))}
              for e in events if e["event"] == "model_used"]
    for m in models:
        m["sha256"] = _str_or_none(m.get("sha256"))
    model_by_type = {m["component_type"]: m for m in models}
    preflight = _obj(first.get("preflight", {}).get("steps"))

    steps = _steps(work_dir, events, proc, preflight, cockpit_types, model_by_type, problems,
                   complete=finished_ev is not None)
    summary = {o: sum(s["outcome"] == o for s in steps) for o in STEP_OUTCOMES}
    aborted = bool(finished_ev.get("aborted")) if finished_ev else False
    exit_code = finished_ev.get("exit_code") if finished_ev else None
    if finished_ev:
        _check_finish(finished_ev, steps, summary, aborted, problems)
    times = [e.get("time") for e in events if isinstance(e.get("time"), str)]
    start = started_ev.get("time") if isinstance(started_ev.get("time"), str) else (times[0] if times else None)
    end = finished_ev.get("time") if finished_ev else (times[-1] if times else None)

    record = {
        "schema": "arto-exec-record",
        "schema_version": SCHEMA_VERSION,
        "run_id": str(started_ev.get("run_id") or work_dir.name),
        "complete": finished_ev is not None,
        "incomplete_reason": None if finished_ev else "the run log ends without run_finished (the run was "
                                                      "interrupted: crash, power loss or kill)",
        "outcome": run_outcome([s["outcome"] for s in steps], complete=finished_ev is not None, aborted=aborted),
        "exit_code": exit_code if isinstance(exit_code, int) else None,
        "aborted": aborted,
        "abort_reason": _str_or_none(finished_ev.get("reason")) if finished_ev else None,
        "summary": summary,
        "started": start,
        "finished": end,
        "duration_s": _duration(start, end),
        "procedure": {"id": str(proc.get("id", "")), "title": str(proc.get("title", "")),
                      "file": _str_or_none(proc.get("file")), "sha256": _str_or_none(proc.get("sha256")),
                      **({"description": str(proc["description"])} if proc.get("description") else {})},
        "cockpit": {k: _str_or_none(cockpit.get(k)) for k in ("id", "title", "file", "sha256")},
        "inputs": inputs,
        "station": _obj(started_ev.get("station")),
        "operator": str(started_ev.get("operator") or ""),
        "seed": started_ev.get("seed") if isinstance(started_ev.get("seed"), int) else None,
        "faults": {str(k): str(v) for k, v in _obj(started_ev.get("faults")).items()},
        "options": _obj(started_ev.get("options")),
        "models": models,
        "requirements": coverage(proc.get("requirements"), steps),
        "steps": steps,
        "problems": problems,
        "generator": {"software": "arto-exec", "version": __version__},
        "compiled": utc_now(),
    }
    record = _finite(record)
    check_record(record)
    build.record = record
    return build


def run_outcome(outcomes: list[str], *, complete: bool, aborted: bool) -> str:
    """One word for the whole run, never PASS unless every step passed in a run that finished."""
    if not complete:
        return "INCOMPLETE"
    if not outcomes:
        return "INCONCLUSIVE"
    code = exit_code_for([Outcome(o) for o in outcomes], aborted)
    if code == 0:
        return "PASS"
    for o in ("ERROR", "FAIL", "INCONCLUSIVE"):
        if o in outcomes:
            return o
    return "ERROR"  # aborted, or steps skipped without a failure


def coverage(declared: Any, steps: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Requirement -> steps -> outcomes, declared requirements first (in file order), then undeclared ones."""
    rows: dict[str, dict[str, Any]] = {}
    for r in declared if isinstance(declared, list) else []:
        if isinstance(r, dict) and r.get("id") is not None:
            rows.setdefault(str(r["id"]), {"id": str(r["id"]), "text": str(r.get("text", "")), "declared": True,
                                           "steps": [], "outcomes": []})
    for s in steps:
        req = s.get("requirement")
        if req is None:
            continue
        row = rows.setdefault(req, {"id": req, "text": "", "declared": False, "steps": [], "outcomes": []})
        row["steps"].append(s["id"])
        row["outcomes"].append(s["outcome"])
    for row in rows.values():
        row["status"] = next((o for o in _SEVERITY if o in row["outcomes"]), "NOT COVERED")
    return list(rows.values())


# ---- steps ------------------------------------------------------------------------------------------------------
def _steps(work_dir, events, proc, preflight, cockpit_types, model_by_type, problems, *, complete):
    plan = [s for s in proc.get("steps", []) if isinstance(s, dict) and s.get("id") is not None] \
        if isinstance(proc.get("steps"), list) else []
    order = [str(s["id"]) for s in plan]
    plan_by_id = {str(s["id"]): s for s in plan}
    started: dict[str, dict] = {}
    finished: dict[str, dict] = {}
    recordings: dict[str, list] = {}
    for e in events:
        sid = e.get("step_id")
        if sid is None:
            continue
        sid = str(sid)
        if sid not in plan_by_id and sid not in order:
            order.append(sid)  # a step the plan did not announce; keep it rather than lose its result
        if e["event"] == "step_started":
            started.setdefault(sid, e)
        elif e["event"] == "step_finished":
            finished[sid] = e
        elif e["event"] == "recording_saved":
            ref = _file_ref(work_dir, e.get("file"), e.get("sha256"), f"recording of step {sid}", problems)
            if ref is not None:
                ref.update(attempt=int(e.get("attempt") or 0),
                           samples=e.get("samples") if isinstance(e.get("samples"), int) else None)
                recordings.setdefault(sid, []).append(ref)
    out = []
    for index, sid in enumerate(order):
        p = plan_by_id.get(sid, {})
        res = _obj(finished.get(sid, {}).get("result"))
        comp = str(p.get("component", res.get("component")))
        ctype = _str_or_none(p.get("component_type")) or cockpit_types.get(comp)
        step = {
            "id": sid,
            "index": index,
            "component": str(res.get("component") or p.get("component") or ""),
            "component_type": ctype,
            "action": str(res.get("action") or p.get("action") or ""),
            "args": _obj(p.get("args")),
            "expect": p.get("expect") if isinstance(p.get("expect"), (str, int)) else None,
            "note": str(p.get("note") or ""),
            "requirement": _str_or_none(res.get("requirement", p.get("requirement"))),
            "started": started.get(sid, {}).get("time"),
            "finished": finished.get(sid, {}).get("time"),
            "recordings": recordings.get(sid, []),
            "model": None,
        }
        if res:
            step.update(_result_fields(work_dir, res, sid, recordings.get(sid, []), problems))
            if step["outcome"] in VERDICT_OUTCOMES and ctype:
                step["model"] = _model_ref(model_by_type.get(ctype))
            if not step["planning"] and isinstance(preflight.get(sid), dict):
                step["planning"] = preflight[sid]
        else:
            interrupted = sid in started
            why = ("the run ended during this step: no result in the run log" if interrupted else
                   "not run: the run ended before this step" if not complete else
                   "not run: the run log has no result for this step")
            step.update(outcome="ERROR" if interrupted else "SKIPPED", cause=why, class_index=None, class_label=None,
                        expected_class=None, confidence=None, abstain_reason=None, attempt=0, attempts=[],
                        timings={}, planning=_obj(preflight.get(sid)), recording=None, evidence={},
                        evidence_files=[], state_before=None, state_after=None)
            if interrupted and recordings.get(sid):
                step["recording"] = recordings[sid][-1]
            if complete:
                problems.append(f"step {sid}: the run finished but logged no result for it")
        out.append(step)
    return out


def _result_fields(work_dir, res, sid, recs, problems) -> dict[str, Any]:
    outcome = str(res.get("outcome"))
    if outcome not in STEP_OUTCOMES:
        problems.append(f"step {sid}: unknown outcome {outcome!r} recorded as ERROR")
        outcome = "ERROR"
    recording = None
    if res.get("recording") is not None:
        name = res["recording"]
        recording = next((r for r in recs if r["file"] == name), None) or _file_ref(
            work_dir, name, res.get("recording_sha256"), f"recording of step {sid}", problems)
    evidence_files: list[dict[str, Any]] = []
    evidence = _evidence(work_dir, _obj(res.get("evidence")), evidence_files, sid, problems)
    attempts = []
    for a in res.get("attempts") or []:
        if isinstance(a, dict):
            a = dict(a)
            a["evidence"] = _evidence(work_dir, _obj(a.get("evidence")), evidence_files, sid, problems)
            attempts.append(a)
    confidence = res.get("confidence")
    return {
        "outcome": outcome,
        "class_index": _int_or_none(res.get("class_index")),
        "class_label": _str_or_none(res.get("class_label")),
        "expected_class": _int_or_none(res.get("expected_class")),
        "confidence": float(confidence) if isinstance(confidence, (int, float)) and 0 <= confidence <= 1 else None,
        "abstain_reason": _str_or_none(res.get("abstain_reason")),
        "cause": _str_or_none(res.get("cause")),
        "attempt": _int_or_none(res.get("attempt")) or 1,
        "attempts": attempts,
        "timings": _obj(res.get("timings")),
        "planning": _obj(res.get("planning")),
        "recording": recording,
        "evidence": evidence,
        "evidence_files": evidence_files,
        "state_before": res.get("state_before"),
        "state_after": res.get("state_after"),
    }


def _evidence(work_dir, value, files, sid, problems):
    """The validator's evidence with file names made relative to the run folder; each file listed once in files."""
    if isinstance(value, dict):
        return {k: _evidence(work_dir, v, files, sid, problems) for k, v in value.items()}
    if isinstance(value, list):
        return [_evidence(work_dir, v, files, sid, problems) for v in value]
    if not isinstance(value, str) or not ("/" in value or _is_file_name(value)):
        return value
    try:
        name = relative_inside(work_dir, value)
    except UnsafePath as exc:
        try:  # validators name their figures relative to the evidence folder they were given
            name = f"{EVIDENCE_DIR}/{relative_inside(work_dir / EVIDENCE_DIR, value)}"
        except UnsafePath:
            if not (_is_file_name(value) or Path(value).is_absolute()):
                return value  # text with a slash in it, not a file
            problems.append(f"step {sid}: evidence file {exc}; not archived")
            return None
    if not any(f["file"] == name for f in files):
        files.append({"file": name, "sha256": sha256_file(work_dir / name)})
    return name


def _is_file_name(text: str) -> bool:
    return Path(text).suffix.lower() in (".png", ".jpg", ".jpeg", ".svg", ".json", ".npz", ".npy", ".csv")


def _file_ref(work_dir, name, sha, what, problems) -> dict[str, Any] | None:
    try:
        path = resolve_inside(work_dir, name)
    except UnsafePath as exc:
        problems.append(f"{what}: {exc}")
        return None
    actual = sha256_file(path)
    if sha is not None and sha != actual:
        problems.append(f"{what}: {name} does not have the sha256 the run log recorded (changed after it was saved)")
    return {"file": name, "sha256": actual}


def _copy_input(info, name, what, build, problems) -> str | None:
    """Keep a copy of the procedure/cockpit file when it is still the one the run used (same sha256)."""
    src, sha = info.get("file"), info.get("sha256")
    if not src or not sha:
        return None
    path = Path(str(src))
    if not path.is_file():
        problems.append(f"{what} file {src} is no longer there; not archived")
        return None
    if sha256_file(path) != sha:
        problems.append(f"{what} file {src} has changed since the run (sha256 differs); not archived")
        return None
    build.inputs[name] = path
    return name


def _component_types(cockpit_file: Path | None) -> dict[str, str]:
    if cockpit_file is None:
        return {}
    import yaml

    try:
        data = yaml.safe_load(cockpit_file.read_text(encoding="utf-8"))
    except (OSError, yaml.YAMLError):
        return {}
    comps = data.get("components") if isinstance(data, dict) else None
    return {str(c["id"]): str(c["type"]) for c in comps or [] if isinstance(c, dict) and "id" in c and "type" in c}


def _check_finish(ev, steps, summary, aborted, problems) -> None:
    logged = _obj(ev.get("summary"))
    if logged and any(int(logged.get(o, 0) or 0) != n for o, n in summary.items()):
        problems.append(f"run_finished summary {logged} disagrees with the step results {summary}")
    code = exit_code_for([Outcome(s["outcome"]) for s in steps], aborted)
    if isinstance(ev.get("exit_code"), int) and ev["exit_code"] != code:
        problems.append(f"run_finished exit code {ev['exit_code']} disagrees with the step results (expected {code})")


def _model_ref(model: dict | None) -> dict | None:
    if not model:
        return None
    return {k: model.get(k) for k in ("type", "version", "sha256") if k in model}


def _duration(start: str | None, end: str | None) -> float | None:
    try:
        return (datetime.fromisoformat(end) - datetime.fromisoformat(start)).total_seconds()  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return None


def _finite(v: Any) -> Any:
    """JSON has no NaN or infinity: a non-finite figure becomes null rather than an unreadable record."""
    if isinstance(v, float):
        return v if math.isfinite(v) else None
    if isinstance(v, dict):
        return {k: _finite(x) for k, x in v.items()}
    if isinstance(v, list):
        return [_finite(x) for x in v]
    return v


def _obj(v: Any) -> dict[str, Any]:
    return dict(v) if isinstance(v, dict) else {}


def _str_or_none(v: Any) -> str | None:
    return None if v is None else str(v)


def _int_or_none(v: Any) -> int | None:
    return v if isinstance(v, int) and not isinstance(v, bool) else None


RECORD_NAME = "record.json"


def record_bytes(record: dict[str, Any]) -> bytes:
    """The record as archived: stable key order, so the same record always gives the same bytes."""
    return (json.dumps(record, indent=2, sort_keys=True, ensure_ascii=False, allow_nan=False) + "\n").encode("utf-8")
