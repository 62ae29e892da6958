"""The sequencer on the ur backend (fakes of ur_rtde) with the real planner and the button's own program."""

from __future__ import annotations

from pathlib import Path

import pytest

from arto_exec.plugins import get_plugins
from arto_exec.procedure.load import load_procedure
from arto_exec.recording import Recording
from arto_exec.robot.supervisor import PROTECTIVE_STOP_ADVICE
from arto_exec.robot.ur import URRobot
from arto_exec.runinfo import Outcome
from arto_exec.runlog import RUNLOG_NAME, read_runlog
from arto_exec.sequencer import Sequencer
from fakes.cell import COCKPIT, HOST, station
from fakes.rtde import FakeUR

planner_mod = pytest.importorskip("arto_exec.planning.planner", reason="the approach planner is not in this build")

PROCEDURE = f"""
schema_version: 1
id: ab_buttons
title: autobrake push-buttons on the real robot
cockpit: {COCKPIT}
steps:
  - {{id: ab_lo, action: press, component: AUTOBRAKE_LO}}
  - {{id: ab_med, action: press, component: AUTOBRAKE_MED}}
  - {{id: ab_max, action: press, component: AUTOBRAKE_MAX}}
"""


def run(tmp_path: Path, inject=None):
    plugins = get_plugins()
    path = tmp_path / "proc.yaml"
    path.write_text(PROCEDURE)
    proc = load_procedure(path, plugins.component_types)
    cp = proc.cockpit
    fake = FakeUR(cp.home_q, tcp_offset_m=cp.tcp_offset_m)
    if inject:
        fake.inject(*inject[0], **inject[1])
    robot = URRobot(HOST, station=station(), rtde_factory=fake.factory(), clock=fake.clock, sleep=lambda s: None,
                    keepalive=False)
    out = Sequencer(procedure=proc, robot=robot, plugins=plugins,
                    planner=planner_mod.Planner(cp, speed_factor=proc.speed_factor), work_dir=tmp_path / "run").run()
    return out, fake, {r.step_id: r for r in out.results}


def test_a_procedure_runs_through_and_every_recording_carries_the_loop_timing(tmp_path):
    out, fake, res = run(tmp_path)
    assert not out.aborted
    for step in ("ab_lo", "ab_med", "ab_max"):
        assert res[step].outcome is not Outcome.ERROR, res[step].cause
        rec = Recording.load(tmp_path / "run" / res[step].recording)
        assert rec.meta["backend"] == "ur" and rec.meta["complete"]
        assert rec.meta["loop_timing"]["cycles"] > 100 and rec.meta["loop_timing"]["overruns"] == 0
        assert rec.meta["program"]["contact"] is True  # the button program found the fake panel
    started = next(e for e in read_runlog(tmp_path / "run" / RUNLOG_NAME) if e["event"] == "run_started")
    assert started["station"]["robot"]["serial_number"] == "20235500001"
    assert fake.commands()[-1] == "stopScript"  # closed at the end


def test_protective_stop_mid_press_errors_the_step_skips_the_rest_and_keeps_the_recording(tmp_path):
    out, fake, res = run(tmp_path, (("protective_stop",), {"on_force_entry": 2, "after_cycles": 60}))
    assert res["ab_lo"].outcome is not Outcome.ERROR
    med = res["ab_med"]
    assert med.outcome is Outcome.ERROR and PROTECTIVE_STOP_ADVICE in med.cause
    assert res["ab_max"].outcome is Outcome.SKIPPED
    assert out.aborted and out.exit_code != 0
    rec = Recording.load(tmp_path / "run" / med.recording)
    assert rec.meta["complete"] is False and "protective stop" in rec.meta["error"] and len(rec) >= 55
    after = fake.commands(since=fake.applied[0][1])
    assert set(after) <= {"forceModeStop", "servoStop", "stopScript"}, after  # stopped, never resumed
    events = [e["event"] for e in read_runlog(tmp_path / "run" / RUNLOG_NAME)]
    assert events[-1] == "run_finished"
