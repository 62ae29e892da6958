"""JSON Schemas of the cockpit and procedure files (printed by ``arto-exec schema``, enforced on load).

Type-specific parts (a component's ``params``, a step's ``args``) are validated against the schemas the component
type plugins declare; the core schema only fixes the shape common to all of them.
"""

from __future__ import annotations

from typing import Any

ID = {"type": "string", "pattern": r"^[A-Za-z][A-Za-z0-9_.\-]*$", "maxLength": 64}
VEC3 = {"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3}
POS_NUM = {"type": "number", "exclusiveMinimum": 0}

COCKPIT_SCHEMA: dict[str, Any] = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "$id": "https://arto-exec.org/schema/cockpit-1.json",
    "title": "arto-exec cockpit",
    "type": "object",
    "additionalProperties": False,
    "required": ["schema_version", "id", "title", "components", "panels"],
    "properties": {
        "schema_version": {"const": 1},
        "id": ID,
        "title": {"type": "string", "minLength": 1},
        "description": {"type": "string"},
        "robot": {
            "type": "object",
            "additionalProperties": False,
            "properties": {
                "model": {"enum": ["UR5e"]},
                "home_q_deg": {"type": "array", "items": {"type": "number"}, "minItems": 6, "maxItems": 6},
                "tcp_offset_m": {"type": "number", "minimum": 0, "maximum": 0.4,
                                 "description": "TCP along the flange z axis (gripper + finger tool)"},
            },
        },
        "workspace": {
            "type": "object",
            "description": "axis-aligned box in the base frame the TCP must never leave",
            "additionalProperties": False,
            "required": ["min", "max"],
            "properties": {"min": VEC3, "max": VEC3},
        },
        "panels": {
            "type": "array",
            "minItems": 1,
            "items": {
                "type": "object",
                "additionalProperties": False,
                "required": ["id", "center", "size"],
                "properties": {
                    "id": ID,
                    "description": {"type": "string"},
                    "center": VEC3,
                    "size": {"type": "array", "items": POS_NUM, "minItems": 3, "maxItems": 3},
                    "normal": VEC3,
                    "x_axis": VEC3,
                },
            },
        },
        "components": {
            "type": "array",
            "minItems": 1,
            "items": {
                "type": "object",
                "additionalProperties": False,
                "required": ["id", "type", "position", "normal", "max_force_n", "params"],
                "properties": {
                    "id": ID,
                    "type": {"type": "string", "minLength": 1},
                    "name": {"type": "string"},
                    "panel": ID,
                    "position": {**VEC3, "description": "contact point [m], base frame"},
                    "normal": {**VEC3, "description": "actuation normal (+z of the component frame)"},
                    "x_axis": {**VEC3, "description": "component x axis (travel direction of levers)"},
                    "body": {
                        "type": "object",
                        "additionalProperties": False,
                        "required": ["size"],
                        "properties": {"size": {"type": "array", "items": POS_NUM, "minItems": 3, "maxItems": 3},
                                       "offset": VEC3},
                    },
                    "max_force_n": {"type": "number", "exclusiveMinimum": 0, "maximum": 150},
                    "max_torque_nm": {"type": "number", "exclusiveMinimum": 0, "maximum": 10},
                    "params": {"type": "object"},
                    "state": {"type": ["string", "integer", "boolean"]},
                },
            },
        },
    },
}

PROCEDURE_SCHEMA: dict[str, Any] = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "$id": "https://arto-exec.org/schema/procedure-1.json",
    "title": "arto-exec procedure",
    "type": "object",
    "additionalProperties": False,
    "required": ["schema_version", "id", "title", "cockpit", "steps"],
    "properties": {
        "schema_version": {"const": 1},
        "id": ID,
        "title": {"type": "string", "minLength": 1},
        "description": {"type": "string"},
        "cockpit": {"type": "string", "minLength": 1, "description": "path of the cockpit file, relative to this file"},
        "requirements": {
            "type": "array",
            "items": {
                "type": "object",
                "additionalProperties": False,
                "required": ["id", "text"],
                "properties": {"id": ID, "text": {"type": "string"}},
            },
        },
        "limits": {
            "type": "object",
            "additionalProperties": False,
            "properties": {
                "max_force_n": {"type": "number", "exclusiveMinimum": 0},
                "max_torque_nm": {"type": "number", "exclusiveMinimum": 0},
            },
        },
        "speed_factor": {"type": "number", "exclusiveMinimum": 0, "maximum": 1},
        "steps": {
            "type": "array",
            "minItems": 1,
            "items": {
                "type": "object",
                "additionalProperties": False,
                "required": ["id", "action", "component"],
                "properties": {
                    "id": ID,
                    "action": {"type": "string", "minLength": 1},
                    "component": ID,
                    "args": {"type": "object"},
                    "expect": {
                        "description": "success (default), failure (a negative test), or a class index",
                        "oneOf": [{"enum": ["success", "failure"]}, {"type": "integer", "minimum": 0}],
                    },
                    "requirement": ID,
                    "retries": {"type": "integer", "minimum": 0, "maximum": 3,
                                "description": "extra attempts after an INCONCLUSIVE verdict"},
                    "independent": {"type": "boolean",
                                    "description": "still run after an earlier ERROR if the robot is able to"},
                    "note": {"type": "string"},
                },
            },
        },
    },
}


def schema_for(kind: str) -> dict[str, Any]:
    return {"procedure": PROCEDURE_SCHEMA, "cockpit": COCKPIT_SCHEMA}[kind]
