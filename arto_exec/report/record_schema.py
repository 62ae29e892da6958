"""JSON Schema of the test record (``record.json`` in every archived run).

The record is versioned by ``schema_version``; a reader refuses a record newer than it knows. Free-form parts
(station details, planning figures, timings, model metrics, validator evidence) are objects whose keys the
producers choose; everything a report or a tool keys on is fixed here.
"""

from __future__ import annotations

from typing import Any

SCHEMA_VERSION = 1
SCHEMA_ID = f"https://arto-exec.org/schema/record-{SCHEMA_VERSION}.json"

STEP_OUTCOMES = ["PASS", "FAIL", "INCONCLUSIVE", "ERROR", "SKIPPED"]
RUN_OUTCOMES = ["PASS", "FAIL", "INCONCLUSIVE", "ERROR", "INCOMPLETE"]
REQUIREMENT_STATUSES = STEP_OUTCOMES + ["NOT COVERED"]

_STR_OR_NULL = {"type": ["string", "null"]}
_INT_OR_NULL = {"type": ["integer", "null"]}
_NUM_OR_NULL = {"type": ["number", "null"]}
_SHA256 = {"type": "string", "pattern": "^[0-9a-f]{64}$"}
_FILE_REF = {
    "type": "object",
    "required": ["file", "sha256"],
    "properties": {"file": {"type": "string"}, "sha256": _SHA256, "samples": _INT_OR_NULL,
                   "attempt": {"type": "integer"}},
}

_STEP = {
    "type": "object",
    "required": ["id", "index", "component", "action", "outcome", "cause", "requirement", "class_index",
                 "class_label", "expected_class", "confidence", "abstain_reason", "recording", "evidence_files"],
    "properties": {
        "id": {"type": "string", "minLength": 1},
        "index": {"type": "integer", "minimum": 0},
        "component": {"type": "string"},
        "component_type": _STR_OR_NULL,
        "action": {"type": "string"},
        "args": {"type": "object"},
        "expect": {"type": ["string", "integer", "null"]},
        "note": {"type": "string"},
        "requirement": _STR_OR_NULL,
        "outcome": {"enum": STEP_OUTCOMES},
        "class_index": _INT_OR_NULL,
        "class_label": _STR_OR_NULL,
        "expected_class": _INT_OR_NULL,
        "confidence": {"type": ["number", "null"], "minimum": 0, "maximum": 1},
        "abstain_reason": _STR_OR_NULL,
        "cause": _STR_OR_NULL,
        "attempt": {"type": "integer", "minimum": 0},
        "attempts": {"type": "array", "items": {"type": "object"}},
        "started": _STR_OR_NULL,
        "finished": _STR_OR_NULL,
        "timings": {"type": "object"},
        "planning": {"type": "object"},
        "recording": {"oneOf": [{"type": "null"}, _FILE_REF]},
        "recordings": {"type": "array", "items": _FILE_REF},
        "evidence": {"type": "object"},
        "evidence_files": {"type": "array", "items": _FILE_REF},
        "model": {"type": ["object", "null"]},
        "state_before": {},
        "state_after": {},
    },
}

RECORD_SCHEMA: dict[str, Any] = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "$id": SCHEMA_ID,
    "title": "arto-exec test record",
    "type": "object",
    "required": ["schema", "schema_version", "run_id", "complete", "outcome", "procedure", "cockpit", "station",
                 "operator", "started", "finished", "seed", "models", "requirements", "steps", "summary",
                 "problems", "generator"],
    "properties": {
        "schema": {"const": "arto-exec-record"},
        "schema_version": {"const": SCHEMA_VERSION},
        "run_id": {"type": "string", "minLength": 1},
        "complete": {"type": "boolean", "description": "false when the run log has no run_finished event"},
        "incomplete_reason": _STR_OR_NULL,
        "outcome": {"enum": RUN_OUTCOMES},
        "exit_code": _INT_OR_NULL,
        "aborted": {"type": "boolean"},
        "abort_reason": _STR_OR_NULL,
        "summary": {"type": "object", "propertyNames": {"enum": STEP_OUTCOMES},
                    "additionalProperties": {"type": "integer", "minimum": 0}},
        "started": _STR_OR_NULL,
        "finished": _STR_OR_NULL,
        "duration_s": _NUM_OR_NULL,
        "procedure": {
            "type": "object",
            "required": ["id", "title", "sha256"],
            "properties": {"id": {"type": "string"}, "title": {"type": "string"}, "file": _STR_OR_NULL,
                           "sha256": _STR_OR_NULL},
        },
        "cockpit": {
            "type": "object",
            "required": ["id", "sha256"],
            "properties": {"id": _STR_OR_NULL, "title": _STR_OR_NULL, "file": _STR_OR_NULL, "sha256": _STR_OR_NULL},
        },
        "inputs": {
            "type": "object",
            "description": "archived copies of the procedure and cockpit files (names inside the run folder)",
            "properties": {"procedure": _STR_OR_NULL, "cockpit": _STR_OR_NULL},
        },
        "station": {
            "type": "object",
            "description": "backend, robot (serial, controller version where known), software version, git commit, "
                           "host",
        },
        "operator": {"type": "string"},
        "seed": _INT_OR_NULL,
        "faults": {"type": "object", "additionalProperties": {"type": "string"}},
        "options": {"type": "object"},
        "models": {
            "type": "array",
            "items": {"type": "object", "required": ["component_type"],
                      "properties": {"component_type": {"type": "string"}, "sha256": _STR_OR_NULL,
                                     "version": {}, "metrics": {}}},
        },
        "requirements": {
            "type": "array",
            "items": {
                "type": "object",
                "required": ["id", "text", "declared", "steps", "outcomes", "status"],
                "properties": {
                    "id": {"type": "string"},
                    "text": {"type": "string"},
                    "declared": {"type": "boolean", "description": "listed in the procedure's requirements"},
                    "steps": {"type": "array", "items": {"type": "string"}},
                    "outcomes": {"type": "array", "items": {"enum": STEP_OUTCOMES}},
                    "status": {"enum": REQUIREMENT_STATUSES},
                },
            },
        },
        "steps": {"type": "array", "items": _STEP},
        "problems": {"type": "array", "items": {"type": "string"},
                     "description": "inconsistencies found while compiling the record (torn log, changed files)"},
        "generator": {"type": "object", "required": ["software", "version"]},
        "compiled": _STR_OR_NULL,
    },
}


def check_record(record: dict[str, Any]) -> None:
    """Raise ``jsonschema.ValidationError`` when a record does not follow the schema."""
    import jsonschema

    jsonschema.Draft202012Validator(RECORD_SCHEMA).validate(record)
