"""IEEE 1636.1 ATML TestResults (2011 namespaces), written with lxml.

    tr:TestResults uuid
      tr:Personnel/tr:SystemOperator       the operator
      tr:ResultSet ID name start/end       the run; tr:Outcome element first, then one tr:Test per step
        tr:Test ID name start/end          tr:Outcome, then tr:TestResult per datum (class, meaning, expected
          tr:TestResult/tr:TestData/c:Datum   class, confidence, abstention, cause, requirement, recording sha256)
      tr:TestStation                       c:Definition/c:Identification/c:ModelName, c:SerialNumber
      tr:UUT UutType="System"              the cockpit
      tr:Extension/arto:Run                procedure and cockpit sha256, seed, models (arto-exec's own namespace)

The IEEE schema files are licensed and not shipped, so the structure follows the published 2011 element names and
order; ``tests/test_report_atml.py`` checks it element by element.
"""

from __future__ import annotations

import uuid
from typing import Any

from .safepath import safe_name

TR = "urn:IEEE-1636.1:2011:01:TestResults"
C = "urn:IEEE-1671:2010:Common"
XSI = "http://www.w3.org/2001/XMLSchema-instance"
ARTO = "https://arto-exec.org/atml/1"
NSMAP = {"tr": TR, "c": C, "xsi": XSI, "arto": ARTO}

# arto-exec outcome -> (ATML outcome value, qualifier)
OUTCOMES = {
    "PASS": ("Passed", None),
    "FAIL": ("Failed", None),
    "INCONCLUSIVE": ("UserDefined", "Inconclusive"),
    "ERROR": ("Errored", None),
    "SKIPPED": ("Skipped", None),
    "INCOMPLETE": ("Terminated", None),
}


def render_atml(record: dict[str, Any]) -> bytes:
    from lxml import etree

    def el(parent, ns: str, tag: str, **attrs: Any):
        e = etree.SubElement(parent, f"{{{ns}}}{tag}")
        for k, v in attrs.items():
            if v is not None:
                e.set(k, str(v))
        return e

    def outcome(parent, value: str, aborted: bool = False) -> None:
        atml, qualifier = OUTCOMES.get(value, ("Errored", None))
        if aborted and value == "ERROR":
            atml = "Aborted"
        el(parent, TR, "Outcome", value=atml, qualifier=qualifier)

    def datum(test, tid: str, name: str, kind: str, value: Any) -> None:
        if value is None:
            return
        res = el(test, TR, "TestResult", ID=f"{tid}.{safe_name(name)}", name=name)
        data = el(res, TR, "TestData")
        d = el(data, C, "Datum")
        d.set(f"{{{XSI}}}type", f"c:{kind}")
        if kind == "string":
            el(d, C, "Value").text = str(value)
        else:
            d.set("value", str(value).lower() if kind == "boolean" else str(value))

    run_id = str(record.get("run_id", ""))
    proc = record.get("procedure", {})
    root = etree.Element(f"{{{TR}}}TestResults", nsmap=NSMAP)
    root.set("uuid", str(uuid.uuid5(uuid.NAMESPACE_URL, f"arto-exec:run:{run_id}")))
    personnel = el(root, TR, "Personnel")
    operator = record.get("operator") or "unknown"
    el(personnel, TR, "SystemOperator", ID=safe_name(operator), name=operator)

    rs = el(root, TR, "ResultSet", ID=f"run-{safe_name(run_id)}", name=proc.get("title") or proc.get("id"),
            startDateTime=record.get("started"), endDateTime=record.get("finished"))
    outcome(rs, record.get("outcome", "INCOMPLETE"), bool(record.get("aborted")))
    for s in record.get("steps", []):
        tid = f"step-{safe_name(s['id'])}"
        test = el(rs, TR, "Test", ID=tid, name=s["id"], startDateTime=s.get("started"),
                  endDateTime=s.get("finished"), callerName=f"{s.get('action', '')} {s.get('component', '')}")
        outcome(test, s["outcome"])
        datum(test, tid, "class_index", "integer", s.get("class_index"))
        datum(test, tid, "class_label", "string", s.get("class_label"))
        datum(test, tid, "expected_class", "integer", s.get("expected_class"))
        datum(test, tid, "confidence", "double", s.get("confidence"))
        datum(test, tid, "abstain_reason", "string", s.get("abstain_reason"))
        datum(test, tid, "cause", "string", s.get("cause"))
        datum(test, tid, "requirement", "string", s.get("requirement"))
        datum(test, tid, "recording_sha256", "string", (s.get("recording") or {}).get("sha256"))

    station = record.get("station", {})
    robot = station.get("robot") if isinstance(station.get("robot"), dict) else {}
    ts = el(root, TR, "TestStation")
    definition = el(ts, C, "Definition", name="arto-exec test station",
                    version=station.get("software_version") or record.get("generator", {}).get("version"))
    ident = el(definition, C, "Identification")
    el(ident, C, "ModelName").text = f"{robot.get('model') or 'UR5e'} ({station.get('backend', '?')} backend)"
    el(ts, C, "SerialNumber").text = str(robot.get("serial") or station.get("host") or "unknown")

    cockpit = record.get("cockpit", {})
    uut = el(root, TR, "UUT", UutType="System")
    udef = el(uut, C, "Definition", name=cockpit.get("title") or cockpit.get("id"))
    uident = el(udef, C, "Identification")
    el(uident, C, "ModelName").text = str(cockpit.get("id") or "cockpit")
    el(uut, C, "SerialNumber").text = str(cockpit.get("id") or "unknown")

    ext = el(root, TR, "Extension")
    run = el(ext, ARTO, "Run", runId=run_id, complete=str(bool(record.get("complete"))).lower(),
             procedureId=proc.get("id"), procedureSha256=proc.get("sha256"), cockpitSha256=cockpit.get("sha256"),
             seed=record.get("seed"), gitCommit=station.get("git_commit"))
    for m in record.get("models", []):
        el(run, ARTO, "Model", componentType=m.get("component_type"), type=m.get("type"), version=m.get("version"),
           sha256=m.get("sha256"))
    return etree.tostring(root, xml_declaration=True, encoding="UTF-8", pretty_print=True)
