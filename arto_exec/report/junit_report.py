"""JUnit XML (junitparser) so CI servers show procedure runs: one testsuite per run, one testcase per step.

FAIL is a ``failure`` with the cause; INCONCLUSIVE is a ``failure`` of type INCONCLUSIVE (a CI server must never
show an unverified step as green); ERROR is an ``error``; SKIPPED is ``skipped``. An incomplete run gets one more
testcase, ``run-completion``, in error.
"""

from __future__ import annotations

import io
from typing import Any

JUNIT_CLASS_SEP = "."


def render_junit(record: dict[str, Any]) -> bytes:
    from junitparser import Error, Failure, JUnitXml, Skipped, TestCase, TestSuite

    proc = record.get("procedure", {})
    suite = TestSuite(proc.get("id") or "procedure")
    if record.get("started"):
        suite.timestamp = str(record["started"])
    for name, value in (("run_id", record.get("run_id")), ("outcome", record.get("outcome")),
                        ("complete", record.get("complete")), ("procedure_title", proc.get("title")),
                        ("procedure_sha256", proc.get("sha256")), ("cockpit_sha256", record["cockpit"].get("sha256")),
                        ("backend", record.get("station", {}).get("backend")), ("operator", record.get("operator")),
                        ("seed", record.get("seed"))):
        if value is not None:
            suite.add_property(name, str(value))
    for s in record.get("steps", []):
        case = TestCase(s["id"], f"{proc.get('id', '')}{JUNIT_CLASS_SEP}{s.get('component', '')}",
                        _step_time(s))
        cause = s.get("cause") or ""
        if s["outcome"] == "FAIL":
            case.result = [Failure(cause or "the action did not have the expected effect", "FAIL")]
        elif s["outcome"] == "INCONCLUSIVE":
            case.result = [Failure(f"inconclusive: {s.get('abstain_reason') or cause}", "INCONCLUSIVE")]
        elif s["outcome"] == "ERROR":
            case.result = [Error(cause or "error", "ERROR")]
        elif s["outcome"] == "SKIPPED":
            case.result = [Skipped(cause or "not run")]
        case.system_out = _step_text(s)
        suite.add_testcase(case)
    if not record.get("complete", False):
        case = TestCase("run-completion", f"{proc.get('id', '')}{JUNIT_CLASS_SEP}run", 0.0)
        case.result = [Error(record.get("incomplete_reason") or "the run did not finish", "INCOMPLETE")]
        suite.add_testcase(case)
    xml = JUnitXml()
    xml.add_testsuite(suite)
    xml.update_statistics()
    buf = io.BytesIO()
    xml.write(buf, pretty=True)
    return buf.getvalue()


def _step_time(s: dict[str, Any]) -> float:
    t = (s.get("timings") or {}).get("total_s")
    return float(t) if isinstance(t, (int, float)) else 0.0


def _step_text(s: dict[str, Any]) -> str:
    rec = s.get("recording") or {}
    lines = [
        f"outcome: {s['outcome']}",
        f"requirement: {s.get('requirement') or '-'}",
        f"action: {s.get('action', '')} on {s.get('component', '')} ({s.get('component_type') or '?'})",
        f"expected class: {s.get('expected_class')}",
        f"validator class: {s.get('class_index')} {s.get('class_label') or ''}".rstrip(),
        f"confidence: {s.get('confidence')}",
    ]
    if s.get("abstain_reason"):
        lines.append(f"abstained: {s['abstain_reason']}")
    if rec:
        lines.append(f"recording: {rec['file']} sha256 {rec['sha256']}")
    return "\n".join(lines)
