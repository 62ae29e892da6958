"""Sequencer outcome semantics, faults, Ctrl-C and exit codes — and a third-party component-type plugin.

The component type here comes from a throwaway external plugin package, discovered through the ``arto_exec``
entry-point group exactly as an installed one would be; validators are scripted per step so every outcome can be
forced; the robot is the kinematic test double of ``scripted_robot``.
"""

from __future__ import annotations

import json
import sys
import textwrap
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from scripted_robot import ScriptedRobot

from arto_exec.plugins import Plugins, hookimpl
from arto_exec.procedure.load import load_procedure
from arto_exec.recording import Recording, sha256_file
from arto_exec.runinfo import Outcome, Verdict
from arto_exec.runlog import read_runlog
from arto_exec.sequencer import Sequencer

PLUGIN_SRC = '''
"""A rocker switch type from outside arto-exec: pushed at one end for a fixed time."""
from arto_exec.components import ROBOT_FAULTS, ActionSpec, ComponentType, FaultSpec
from arto_exec.plugins import hookimpl


class Rocker(ComponentType):
    name = "rocker"
    description = "rocker switch, pushed at one end"
    classes = {0: "not rocked", 1: "rocked"}
    actions = {"rock": ActionSpec("rock", "push the rocker", {"type": "object", "additionalProperties": False,
                                                              "properties": {"force_n": {"type": "number"}}})}
    faults = {"jammed": FaultSpec("jammed", 0, "does not move"), **ROBOT_FAULTS}
    params_schema = {"type": "object", "required": ["force_n"], "properties": {"force_n": {"type": "number"}}}

    def success_class(self, component, action, args, state):
        return 1

    def commanded_load(self, component, action, args):
        return float(args.get("force_n", component.params["force_n"])), 0.0

    def actuate(self, ctx):
        force = self.commanded_load(ctx.component, ctx.action, ctx.args)[0]
        for k in range(200):
            if force == 13 and k == 50:
                raise ZeroDivisionError("bug in the rocker program")
            ctx.force_mode([0, 0, 1, 0, 0, 0], [0, 0, -force, 0, 0, 0], [0.1, 0.1, 0.02, 0.2, 0.2, 0.2])
            ctx.cycle()
        ctx.notes["pushed_cycles"] = 200
        if force == 7:  # what a program reports when its own sensors show the action had no effect
            ctx.notes["failure"] = "the rocker was not where the cockpit file has it"
        if force == 8:  # ... and when nothing was actuated at all
            ctx.notes["failure"] = ctx.notes["untested"] = "the finger never met the rocker"


@hookimpl
def arto_component_types():
    return [Rocker()]
'''

COCKPIT = """
schema_version: 1
id: toy
title: toy cockpit
panels: [{id: wall, center: [0, 0.8, 0.2], size: [1, 0.02, 1]}]
components:
  - {id: R1, type: rocker, position: [-0.1, 0.6, 0.3], normal: [0, -1, 0], max_force_n: 20, params: {force_n: 5}}
  - {id: R2, type: rocker, position: [0.0, 0.6, 0.3], normal: [0, -1, 0], max_force_n: 20, params: {force_n: 5}}
  - {id: R3, type: rocker, position: [0.1, 0.6, 0.3], normal: [0, -1, 0], max_force_n: 20, params: {force_n: 5}}
"""


def procedure_text(steps: str) -> str:
    return "schema_version: 1\nid: toyproc\ntitle: toy procedure\ncockpit: toy.yaml\n" \
           "requirements: [{id: RQ, text: rockers rock}]\nsteps:\n" + textwrap.indent(textwrap.dedent(steps), "  ")


@pytest.fixture
def rocker_plugin(tmp_path, monkeypatch):
    """Install the throwaway package: its module plus a dist-info with the entry point, on sys.path."""
    site = tmp_path / "site"
    (site / "toy_rocker").mkdir(parents=True)
    (site / "toy_rocker" / "__init__.py").write_text(PLUGIN_SRC)
    dist = site / "toy_rocker-0.1.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: toy-rocker\nVersion: 0.1\n")
    (dist / "entry_points.txt").write_text("[arto_exec]\nrocker = toy_rocker\n")
    monkeypatch.syspath_prepend(str(site))
    yield
    sys.modules.pop("toy_rocker", None)


class ScriptedValidator:
    """Answers per step id: a class index, or None to abstain; raises for 'boom'."""

    def __init__(self, answers: dict[str, list]):
        self.answers = {k: list(v) for k, v in answers.items()}

    def validate(self, recording, *, component, expected_class, evidence_dir):
        step = recording.meta["step_id"]
        answer = self.answers.get(step, [expected_class]).pop(0) if self.answers.get(step) else expected_class
        if answer == "boom":
            raise RuntimeError("model crashed")
        if answer is None:
            return Verdict(None, "", 0.4, abstain_reason="confidence 0.40 below the threshold 0.90")
        return Verdict(answer, "", 0.99)

    def info(self):
        return {"type": "scripted", "version": "1", "sha256": "0" * 64}


class ValidatorPlugin:
    def __init__(self, validator):
        self.validator = validator

    @hookimpl
    def arto_validator(self, component_type, model_dir):
        return self.validator


@dataclass
class _Traj:
    q: np.ndarray


@dataclass
class _Approach:
    move: _Traj
    entry: _Traj

    def figures(self):
        return {"path_length_rad": 0.0, "duration_s": 0.02, "min_clearance_m": 0.1, "planning_time_ms": 0.0}


class HoldPlanner:
    """Keeps the arm where it is: the outcome semantics under test do not depend on the path."""

    def plan_approach(self, q, component, states, spec):
        return _Approach(_Traj(np.repeat(q[None], 10, 0)), _Traj(np.repeat(q[None], 5, 0)))

    def plan_retract(self, q, component, states, spec):
        return _Traj(np.repeat(q[None], 5, 0))

    def move(self, q, goal, states):
        return _Traj(np.repeat(q[None], 5, 0))


def run(tmp_path, steps: str, answers=None, **robot_kw):
    tmp_path.mkdir(parents=True, exist_ok=True)
    (tmp_path / "toy.yaml").write_text(COCKPIT)
    (tmp_path / "p.yaml").write_text(procedure_text(steps))
    plugins = Plugins()
    plugins.register(ValidatorPlugin(ScriptedValidator(answers or {})), "scripted_validator")
    proc = load_procedure(tmp_path / "p.yaml", plugins.component_types)
    robot = ScriptedRobot(q0=proc.cockpit.home_q, **robot_kw)
    seq = Sequencer(procedure=proc, robot=robot, plugins=plugins, planner=HoldPlanner(), work_dir=tmp_path / "run",
                    seed=1)
    out = seq.run()
    return out, robot, {r.step_id: r for r in out.results}


THREE = """
- {id: s1, action: rock, component: R1, requirement: RQ}
- {id: s2, action: rock, component: R2, requirement: RQ}
- {id: s3, action: rock, component: R3, requirement: RQ}
"""


def test_external_plugin_is_discovered_and_described(rocker_plugin):
    plugins = Plugins()
    assert "rocker" in plugins.component_types
    entry = next(p for p in plugins.describe() if p["name"] == "rocker")
    assert entry["version"] == "toy-rocker 0.1"
    ct = entry["component_types"][0]
    assert ct["actions"].keys() == {"rock"} and ct["classes"] == {"0": "not rocked", "1": "rocked"}
    assert ct["faults"]["jammed"] == 0


def test_all_pass_exit_0_and_run_log_complete(rocker_plugin, tmp_path):
    out, robot, res = run(tmp_path, THREE)
    assert out.exit_code == 0 and [r.outcome for r in out.results] == [Outcome.PASS] * 3
    events = [e["event"] for e in read_runlog(out.work_dir / "runlog.jsonl")]
    assert events[0] == "run_started" and events[-1] == "run_finished"
    assert events.count("step_finished") == 3 and events.count("recording_saved") == 3
    rec_path = out.work_dir / res["s1"].recording
    assert sha256_file(rec_path) == res["s1"].recording_sha256
    rec = Recording.load(rec_path)
    assert len(rec) == 200 and rec.meta["complete"] and rec.meta["program"] == {"pushed_cycles": 200}
    # force mode was stopped after every actuation and the F/T sensor zeroed before each
    names = [c[0] for c in robot.calls]
    assert names.count("zero_ft_sensor") == 3 and names.count("force_mode_stop") >= 3


def test_fail_carries_class_and_cause_and_the_run_goes_on(rocker_plugin, tmp_path):
    out, _, res = run(tmp_path, THREE, answers={"s2": [0]})
    assert out.exit_code == 1
    assert res["s2"].outcome is Outcome.FAIL and res["s2"].class_index == 0
    assert res["s2"].cause == "not rocked" and res["s2"].class_label == "not rocked"
    assert res["s1"].outcome is res["s3"].outcome is Outcome.PASS


def test_inconclusive_is_retried_and_every_attempt_kept(rocker_plugin, tmp_path):
    steps = "- {id: s1, action: rock, component: R1, retries: 2}\n"
    out, _, res = run(tmp_path, steps, answers={"s1": [None, 1]})
    assert out.exit_code == 0 and res["s1"].outcome is Outcome.PASS and res["s1"].attempt == 2
    assert [a["outcome"] for a in res["s1"].attempts] == ["INCONCLUSIVE"]
    assert (out.work_dir / "recordings" / "s1_a1.npz").exists() and (out.work_dir / "recordings" / "s1_a2.npz").exists()


def test_inconclusive_without_retries_leaves_the_state_unknown(rocker_plugin, tmp_path):
    steps = """
    - {id: s1, action: rock, component: R1}
    - {id: s2, action: rock, component: R1}
    - {id: s3, action: rock, component: R2}
    """
    out, _, res = run(tmp_path, steps, answers={"s1": [None]})
    assert out.exit_code == 1
    assert res["s1"].outcome is Outcome.INCONCLUSIVE and "below the threshold" in res["s1"].cause
    assert res["s2"].outcome is Outcome.SKIPPED and "unknown after step s1" in res["s2"].cause
    assert res["s3"].outcome is Outcome.PASS


def test_protective_stop_mid_step_stops_robot_keeps_recording_skips_rest(rocker_plugin, tmp_path):
    out, robot, res = run(tmp_path, THREE, trip_at_force_cycle=350)  # s1 has 200 cycles; s2 trips at its 150th
    assert out.exit_code == 3 and out.aborted
    assert res["s1"].outcome is Outcome.PASS
    assert res["s2"].outcome is Outcome.ERROR and "protective stop" in res["s2"].cause
    assert "wait 5 s" in res["s2"].cause  # the operator is told what to do
    assert res["s3"].outcome is Outcome.SKIPPED
    assert ("stop",) in robot.calls and robot.motion_after_stop() == []
    partial = Recording.load(out.work_dir / res["s2"].recording)
    assert 100 < len(partial) < 200 and partial.meta["complete"] is False
    finished = [e for e in read_runlog(out.work_dir / "runlog.jsonl") if e["event"] == "run_finished"][0]
    assert finished["exit_code"] == 3 and finished["summary"]["SKIPPED"] == 1


def test_independent_step_runs_after_a_software_error_when_the_robot_can(rocker_plugin, tmp_path):
    steps = """
    - {id: s1, action: rock, component: R1}
    - {id: s2, action: rock, component: R2}
    - {id: s3, action: rock, component: R3, independent: true}
    """
    out, robot, res = run(tmp_path, steps, answers={"s1": ["boom"]})
    assert res["s1"].outcome is Outcome.ERROR and "model crashed" in res["s1"].cause
    assert res["s2"].outcome is Outcome.SKIPPED
    assert res["s3"].outcome is Outcome.PASS
    assert out.exit_code == 3


def test_ctrl_c_stops_the_robot_and_keeps_results(rocker_plugin, tmp_path):
    out, robot, res = run(tmp_path, THREE, interrupt_at_force_cycle=250)
    assert out.exit_code == 3
    assert res["s1"].outcome is Outcome.PASS
    assert res["s2"].outcome is Outcome.ERROR and "Ctrl-C" in res["s2"].cause
    assert res["s3"].outcome is Outcome.SKIPPED
    assert ("stop",) in robot.calls and robot.motion_after_stop() == []
    assert (out.work_dir / res["s2"].recording).exists()


def test_expected_failure_passes_when_the_control_does_not_actuate(rocker_plugin, tmp_path):
    steps = "- {id: s1, action: rock, component: R1, expect: failure}\n"
    out, _, res = run(tmp_path, steps, answers={"s1": [0]})
    assert res["s1"].outcome is Outcome.PASS and out.exit_code == 0
    out, _, res = run(tmp_path / "again", steps, answers={"s1": [1]})
    assert res["s1"].outcome is Outcome.FAIL and "expected the action to fail" in res["s1"].cause


def test_program_reported_failure_is_never_a_pass_whatever_the_validator_says(rocker_plugin, tmp_path):
    steps = """
    - {id: s1, action: rock, component: R1, args: {force_n: 7}}
    - {id: s2, action: rock, component: R2}
    """
    out, _, res = run(tmp_path, steps, answers={"s1": [1]})  # the validator would pass it
    assert res["s1"].outcome is Outcome.INCONCLUSIVE and out.exit_code == 1
    assert res["s1"].cause.startswith("actuation program: the rocker was not where the cockpit file has it")
    assert res["s1"].state_after is None  # unknown: nothing says what the program left behind
    assert res["s2"].outcome is Outcome.PASS
    # a validator that agrees with the program: FAIL, with both causes
    out, _, res = run(tmp_path / "again", steps, answers={"s1": [0]})
    assert res["s1"].outcome is Outcome.FAIL and res["s1"].class_index == 0
    assert res["s1"].cause == "not rocked; the actuation program saw it too: the rocker was not where the cockpit file has it"


def test_negative_test_is_supported_by_a_program_failure_but_not_by_an_untested_action(rocker_plugin, tmp_path):
    steps = """
    - {id: blocked, action: rock, component: R1, args: {force_n: 7}, expect: failure}
    - {id: missed, action: rock, component: R2, args: {force_n: 8}, expect: failure}
    """
    out, _, res = run(tmp_path, steps, answers={"blocked": [0], "missed": [0]})
    assert res["blocked"].outcome is Outcome.PASS  # it did not rock, as expected, and the program saw why
    assert res["missed"].outcome is Outcome.INCONCLUSIVE  # nothing was tried: no verdict either way
    assert "the finger never met the rocker" in res["missed"].cause


def test_no_validator_means_inconclusive_never_pass(rocker_plugin, tmp_path):
    (tmp_path / "toy.yaml").write_text(COCKPIT)
    (tmp_path / "p.yaml").write_text(procedure_text("- {id: s1, action: rock, component: R1}\n"))
    plugins = Plugins(disabled=["arto_exec.learn.plugin"])
    proc = load_procedure(tmp_path / "p.yaml", plugins.component_types)
    out = Sequencer(procedure=proc, robot=ScriptedRobot(q0=proc.cockpit.home_q), plugins=plugins,
                    planner=HoldPlanner(), work_dir=tmp_path / "run").run()
    assert out.results[0].outcome is Outcome.INCONCLUSIVE and out.exit_code == 1
    assert "no validator" in out.results[0].cause


def test_step_results_are_json_in_the_log(rocker_plugin, tmp_path):
    out, _, _ = run(tmp_path, THREE, answers={"s3": [0]})
    steps = [e["result"] for e in read_runlog(out.work_dir / "runlog.jsonl") if e["event"] == "step_finished"]
    assert [s["outcome"] for s in steps] == ["PASS", "PASS", "FAIL"]
    json.dumps(steps)


def test_program_bug_is_an_error_with_robot_stopped_and_recording_kept(rocker_plugin, tmp_path):
    steps = """
    - {id: s1, action: rock, component: R1, args: {force_n: 13}}
    - {id: s2, action: rock, component: R2}
    """
    out, robot, res = run(tmp_path, steps)
    assert out.exit_code == 3
    assert res["s1"].outcome is Outcome.ERROR and "software fault" in res["s1"].cause
    assert "bug in the rocker program" in res["s1"].cause
    assert res["s2"].outcome is Outcome.SKIPPED
    assert ("stop",) in robot.calls and robot.motion_after_stop() == []
    assert len(Recording.load(out.work_dir / res["s1"].recording)) == 50
    faults = [e for e in read_runlog(out.work_dir / "runlog.jsonl") if e["event"] == "software_fault"]
    assert faults and "ZeroDivisionError" in faults[0]["traceback"]


def test_step_whose_precondition_no_longer_holds_is_skipped(tmp_path):
    """After a failed toggle the switch is still where it was: the next step's premise is false, so it is skipped
    instead of commanding a motion planned for another state."""
    from repo_paths import COCKPIT

    plugins = Plugins()
    plugins.register(ValidatorPlugin(ScriptedValidator({"sw_off": [0]})), "scripted_validator")
    (tmp_path / "p.yaml").write_text(
        f"schema_version: 1\nid: sw\ntitle: t\ncockpit: {COCKPIT}\nsteps:\n"
        "  - {id: sw_off, action: toggle, component: ANTI_SKID, args: {to: 'OFF'}}\n"
        "  - {id: sw_on, action: toggle, component: ANTI_SKID, args: {to: 'ON'}}\n")
    proc = load_procedure(tmp_path / "p.yaml", plugins.component_types)

    seq = Sequencer(procedure=proc, robot=ScriptedRobot(q0=proc.cockpit.home_q), plugins=plugins,
                    planner=HoldPlanner(), work_dir=tmp_path / "run")
    out = seq.run()
    res = {r.step_id: r for r in out.results}
    assert res["sw_off"].outcome is Outcome.FAIL
    assert res["sw_on"].outcome is Outcome.SKIPPED and "already at ON" in res["sw_on"].cause
