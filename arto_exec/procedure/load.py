"""Load and check cockpit and procedure files: everything that can be known before the robot moves.

All problems are collected and reported together, one line each (``file:line:column: field: message``).
"""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

import jsonschema
import numpy as np

from ..components import ComponentType
from ..errors import InputError, InputProblem
from .model import (
    DEFAULT_HOME_Q_DEG,
    DEFAULT_TCP_OFFSET_M,
    Cockpit,
    Component,
    Panel,
    Procedure,
    Requirement,
    Step,
    file_sha256,
    frame_from,
)
from .schema import COCKPIT_SCHEMA, PROCEDURE_SCHEMA
from .yamlsource import YamlDoc, format_path, load_yaml

DEFAULT_SPEED_FACTOR = 0.25  # fraction of the UR5e joint limits used near panels (conservative)
DEFAULT_WORKSPACE = (np.array([-1.0, -0.3, -0.4]), np.array([0.6, 1.0, 0.9]))


def full_schema(kind: str, types: dict[str, ComponentType]) -> dict[str, Any]:
    """The core schema plus the type-specific parts the installed component types declare."""
    if kind == "cockpit":
        schema = copy.deepcopy(COCKPIT_SCHEMA)
        item = schema["properties"]["components"]["items"]
        item["properties"]["type"]["enum"] = sorted(types)
        item["allOf"] = [
            {
                "if": {"properties": {"type": {"const": name}}, "required": ["type"]},
                "then": {"properties": {"params": ct.params_schema, **({"state": ct.state_schema} if ct.state_schema else {})}},
            }
            for name, ct in sorted(types.items())
        ]
        return schema
    if kind == "procedure":
        schema = copy.deepcopy(PROCEDURE_SCHEMA)
        step = schema["properties"]["steps"]["items"]
        actions = sorted({a for ct in types.values() for a in ct.actions})
        step["properties"]["action"]["enum"] = actions
        step["$comment"] = "args are validated against the schema of the action of the component's type"
        step["x-actions"] = {
            name: {a.name: a.args_schema for a in ct.actions.values()} for name, ct in sorted(types.items())
        }
        return schema
    raise KeyError(kind)


def _schema_problems(doc: YamlDoc, schema: dict, data: Any, base: tuple = ()) -> list[InputProblem]:
    validator = jsonschema.Draft202012Validator(schema)
    problems = []
    for err in sorted(validator.iter_errors(data), key=lambda e: (list(map(str, e.absolute_path)), e.message)):
        path = base + tuple(err.absolute_path)
        if err.validator == "additionalProperties":
            extra = sorted(set(err.instance) - set(err.schema.get("properties", {})))
            for key in extra:
                problems.append(doc.problem(path + (key,), f"unknown field '{key}'", key=True))
            continue
        if err.validator == "required":
            missing = err.message.split("'")[1] if "'" in err.message else err.message
            problems.append(doc.problem(path, f"missing required field '{missing}'"))
            continue
        if err.validator in ("if", "allOf", "then"):
            continue  # the nested error is reported on its own
        problems.append(doc.problem(path, _short(err)))
    return problems


def _short(err: jsonschema.ValidationError) -> str:
    v = err.validator
    inst = err.instance
    if v == "type":
        want = err.validator_value
        want = " or ".join(want) if isinstance(want, list) else want
        shown = "" if isinstance(inst, (dict, list)) else f" {_repr(inst)}"
        return f"expected {want}, got {type_name(inst)}{shown}"
    if v == "enum":
        return f"{_repr(inst)} is not one of {', '.join(map(str, err.validator_value))}"
    if v == "const":
        return f"must be {err.validator_value!r}, got {_repr(inst)}"
    if v in ("minimum", "exclusiveMinimum", "maximum", "exclusiveMaximum"):
        op = {"minimum": ">=", "exclusiveMinimum": ">", "maximum": "<=", "exclusiveMaximum": "<"}[v]
        return f"{_repr(inst)} out of range: must be {op} {err.validator_value}"
    if v in ("minItems", "maxItems"):
        return f"has {len(inst)} items, needs {'at least' if v == 'minItems' else 'at most'} {err.validator_value}"
    if v == "pattern":
        return f"{_repr(inst)} is not a valid identifier (letters, digits, _ . -; starting with a letter)"
    if v == "minLength":
        return "must not be empty"
    if v == "maxLength":
        return f"longer than {err.validator_value} characters"
    if v == "not" and isinstance(err.validator_value, dict) and "const" in err.validator_value:
        return f"must not be {err.validator_value['const']!r}"
    if v == "oneOf":
        return f"{_repr(inst)} is not valid here"
    return err.message


def type_name(v: Any) -> str:
    return {dict: "mapping", list: "list", str: "string", bool: "boolean", int: "integer", float: "number"}.get(
        type(v), "null" if v is None else type(v).__name__
    )


def _repr(v: Any) -> str:
    s = repr(v) if not isinstance(v, (dict, list)) else type_name(v)
    return s if len(s) <= 40 else s[:37] + "..."


# ---- cockpit ------------------------------------------------------------------------------------------------------
def load_cockpit(path: str | Path, types: dict[str, ComponentType], *, display: str | None = None) -> Cockpit:
    doc = load_yaml(path, display=display)
    data = doc.data
    problems: list[InputProblem] = []
    if not isinstance(data, dict):
        raise InputError(doc.problem((), f"a cockpit file must be a mapping, got {type_name(data)}"))
    problems += _schema_problems(doc, COCKPIT_SCHEMA, data)
    if problems:
        raise InputError(problems)

    panels = []
    seen: dict[str, tuple] = {}
    for i, p in enumerate(data["panels"]):
        where = ("panels", i)
        if p["id"] in seen:
            problems.append(doc.problem(where + ("id",), f"duplicate panel id '{p['id']}'"))
        seen[p["id"]] = where
        try:
            rot = frame_from(p.get("normal", [0, 0, 1]), p.get("x_axis", [1, 0, 0] if "normal" not in p else None))
        except ValueError as exc:
            problems.append(doc.problem(where + ("normal",), str(exc)))
            continue
        panels.append(Panel(p["id"], np.array(p["center"], float), np.array(p["size"], float), rot,
                            p.get("description", "")))

    components: dict[str, Component] = {}
    for i, c in enumerate(data["components"]):
        where = ("components", i)
        cid = c["id"]
        if cid in components or cid in seen:
            problems.append(doc.problem(where + ("id",), f"duplicate id '{cid}'"))
            continue
        ct = types.get(c["type"])
        if ct is None:
            problems.append(doc.problem(where + ("type",), f"unknown component type '{c['type']}' "
                                        f"(installed: {', '.join(sorted(types))})"))
            continue
        if c.get("panel") is not None and c["panel"] not in seen:
            problems.append(doc.problem(where + ("panel",), f"unknown panel '{c['panel']}'"))
        sub = _schema_problems(doc, ct.params_schema, c["params"], where + ("params",))
        if ct.state_schema and "state" in c:
            sub += _schema_problems(doc, ct.state_schema, c["state"], where + ("state",))
        problems += sub
        if sub:
            continue
        try:
            rot = frame_from(c["normal"], c.get("x_axis"))
        except ValueError as exc:
            key = "x_axis" if "x_axis" in str(exc) else "normal"
            problems.append(doc.problem(where + (key,), str(exc)))
            continue
        body = c.get("body") or {}
        comp = Component(
            id=cid, type=c["type"], position=np.array(c["position"], float), rotation=rot,
            max_force_n=float(c["max_force_n"]), max_torque_nm=float(c.get("max_torque_nm", 2.0)),
            params=c["params"], state=c.get("state", ct.state_schema.get("default")), name=c.get("name", ""),
            panel=c.get("panel"), body_size=np.array(body["size"], float) if body else None,
            body_offset=np.array(body.get("offset", [0, 0, 0]), float), index=i,
        )
        for path, msg in ct.check_component(comp):
            problems.append(doc.problem(where + tuple(path), msg))
        components[cid] = comp

    robot = data.get("robot", {})
    ws = data.get("workspace")
    ws_min, ws_max = (np.array(ws["min"], float), np.array(ws["max"], float)) if ws else DEFAULT_WORKSPACE
    if ws and np.any(ws_min >= ws_max):
        problems.append(doc.problem(("workspace",), "min must be below max on every axis"))
    for cid, comp in components.items():
        if np.any(comp.position < ws_min) or np.any(comp.position > ws_max):
            problems.append(doc.problem(("components", comp.index, "position"),
                                        "outside the cockpit workspace envelope"))
    if problems:
        raise InputError(problems)
    return Cockpit(
        id=data["id"], title=data["title"], file=Path(path), sha256=file_sha256(Path(path)), components=components,
        panels=panels, workspace_min=ws_min, workspace_max=ws_max,
        tcp_offset_m=float(robot.get("tcp_offset_m", DEFAULT_TCP_OFFSET_M)),
        home_q=np.deg2rad(np.array(robot.get("home_q_deg", DEFAULT_HOME_Q_DEG), float)), doc=doc,
    )


# ---- procedure ----------------------------------------------------------------------------------------------------
def load_procedure(path: str | Path, types: dict[str, ComponentType]) -> Procedure:
    """Load a procedure and its cockpit and run every check that needs no robot. Raises InputError."""
    path = Path(path)
    doc = load_yaml(path)
    data = doc.data
    if not isinstance(data, dict):
        raise InputError(doc.problem((), f"a procedure file must be a mapping, got {type_name(data)}"))
    problems = _schema_problems(doc, PROCEDURE_SCHEMA, data)
    if problems:
        raise InputError(problems)

    cockpit_path = (path.parent / data["cockpit"]).resolve()
    if not cockpit_path.is_file():
        raise InputError(doc.problem(("cockpit",), f"cockpit file not found: {data['cockpit']}"))
    cockpit = load_cockpit(cockpit_path, types, display=_display(cockpit_path))

    reqs: list[Requirement] = []
    req_ids: set[str] = set()
    for i, r in enumerate(data.get("requirements", [])):
        if r["id"] in req_ids:
            problems.append(doc.problem(("requirements", i, "id"), f"duplicate requirement id '{r['id']}'"))
        req_ids.add(r["id"])
        reqs.append(Requirement(r["id"], r["text"]))

    limits = data.get("limits", {})
    max_f = limits.get("max_force_n")
    max_t = limits.get("max_torque_nm")
    steps: list[Step] = []
    step_ids: set[str] = set()
    states = cockpit.initial_states()
    for i, s in enumerate(data["steps"]):
        where = ("steps", i)
        step = Step(id=s["id"], action=s["action"], component=s["component"], args=s.get("args", {}),
                    expect=s.get("expect", "success"), requirement=s.get("requirement"),
                    retries=s.get("retries", 0), independent=s.get("independent", False), note=s.get("note", ""),
                    index=i)
        steps.append(step)
        if step.id in step_ids:
            problems.append(doc.problem(where + ("id",), f"duplicate step id '{step.id}'"))
        step_ids.add(step.id)
        if step.requirement is not None and step.requirement not in req_ids:
            problems.append(doc.problem(where + ("requirement",), f"unknown requirement '{step.requirement}'"))
        comp = cockpit.components.get(step.component)
        if comp is None:
            problems.append(doc.problem(where + ("component",), f"unknown component '{step.component}' "
                                        f"in cockpit {cockpit.id}"))
            continue
        ct = types[comp.type]
        action = ct.actions.get(step.action)
        if action is None:
            problems.append(doc.problem(where + ("action",), f"a {comp.type} does not support '{step.action}' "
                                        f"(supported: {', '.join(sorted(ct.actions))})"))
            continue
        sub = _schema_problems(doc, action.args_schema, step.args, where + ("args",))
        problems += sub
        if sub:
            continue
        if isinstance(step.expect, int) and step.expect not in ct.classes:
            problems.append(doc.problem(where + ("expect",), f"class {step.expect} is not a {comp.type} class "
                                        f"({', '.join(map(str, sorted(ct.classes)))})"))
        state = states[comp.id]
        expects_success = step.expect == "success" or step.expect == ct.success_class(comp, step.action, step.args,
                                                                                        state)
        step_problems = ct.check_step(comp, step.action, step.args, state)
        if expects_success:
            for p, msg in step_problems:
                problems.append(doc.problem(where + tuple(p), msg))
        force, torque = ct.commanded_load(comp, step.action, step.args)
        fkey = ("args", "force_n") if "force_n" in step.args else ("component",)
        tkey = ("args", "torque_nm") if "torque_nm" in step.args else ("component",)
        if force > comp.max_force_n:
            problems.append(doc.problem(where + fkey, f"commanded force {force:g} N exceeds the maximum "
                                        f"{comp.max_force_n:g} N of {comp.id}"))
        if max_f is not None and force > max_f:
            problems.append(doc.problem(where + fkey, f"commanded force {force:g} N exceeds the procedure "
                                        f"limit {max_f:g} N"))
        if torque > comp.max_torque_nm:
            problems.append(doc.problem(where + tkey, f"commanded torque {torque:g} N m exceeds the maximum "
                                        f"{comp.max_torque_nm:g} N m of {comp.id}"))
        if max_t is not None and torque > max_t:
            problems.append(doc.problem(where + tkey, f"commanded torque {torque:g} N m exceeds the procedure "
                                        f"limit {max_t:g} N m"))
        if expects_success and not step_problems:
            states[comp.id] = ct.next_state(comp, step.action, step.args, state)
    if problems:
        raise InputError(problems)
    return Procedure(
        id=data["id"], title=data["title"], file=path, sha256=file_sha256(path), cockpit=cockpit, steps=steps,
        requirements=reqs, max_force_n=max_f, max_torque_nm=max_t,
        speed_factor=float(data.get("speed_factor", DEFAULT_SPEED_FACTOR)), description=data.get("description", ""),
        doc=doc,
    )


def _display(p: Path) -> str:
    try:
        return str(p.relative_to(Path.cwd()))
    except ValueError:
        return str(p)


__all__ = ["load_cockpit", "load_procedure", "full_schema", "format_path"]
