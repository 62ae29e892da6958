"""The test record built from a run log: what it says about complete, interrupted and inconsistent runs."""

from __future__ import annotations

import json
from pathlib import Path

import jsonschema
import pytest
from repo_paths import COCKPIT
from test_report_support import MODEL_SHA, PROCEDURE_ID, make_run

from arto_exec.recording import sha256_file
from arto_exec.report import RECORD_SCHEMA, build_record
from arto_exec.report.record import coverage, run_outcome
from arto_exec.runlog import RUNLOG_NAME


@pytest.fixture
def run_dir(tmp_path: Path) -> Path:
    return make_run(tmp_path / "work" / "r0000001")


def by_id(record):
    return {s["id"]: s for s in record["steps"]}


def test_complete_run_record_holds_everything_the_report_needs(run_dir):
    build = build_record(run_dir)
    rec = build.record
    jsonschema.Draft202012Validator(RECORD_SCHEMA).validate(rec)
    assert rec["schema_version"] == 1 and rec["complete"] is True and rec["problems"] == []
    assert rec["run_id"] == "r0000001" and rec["procedure"]["id"] == PROCEDURE_ID
    assert rec["cockpit"]["sha256"] == sha256_file(COCKPIT)
    assert rec["station"]["robot"]["serial"] == "sim-0001" and rec["station"]["git_commit"] == "abc123"
    assert rec["operator"] == "J. Tester" and rec["seed"] == 7 and rec["faults"] == {"ab_med": "stiff_spring"}
    assert [m["component_type"] for m in rec["models"]] == ["button", "knob"]
    assert rec["models"][0]["sha256"] == MODEL_SHA and rec["models"][0]["metrics"] == {"f1": 0.99}
    # an aborted run with a FAIL and an ERROR is an ERROR run; every outcome is counted
    assert rec["outcome"] == "ERROR" and rec["aborted"] and rec["exit_code"] == 3
    assert rec["summary"] == {"PASS": 1, "FAIL": 1, "INCONCLUSIVE": 1, "ERROR": 1, "SKIPPED": 1}
    steps = by_id(rec)
    assert [s["id"] for s in rec["steps"]] == ["ab_lo", "ab_med", "spd_up_1", "alt_up_3", "ab_max"]
    assert steps["ab_lo"]["outcome"] == "PASS" and steps["ab_lo"]["class_index"] == 1
    assert steps["ab_lo"]["class_label"] == "actuated" and 0.95 < steps["ab_lo"]["confidence"] <= 1
    assert steps["ab_lo"]["component_type"] == "button" and steps["ab_lo"]["model"]["sha256"] == MODEL_SHA
    assert steps["ab_med"]["outcome"] == "FAIL" and steps["ab_med"]["cause"] == "not pressed (pressed the frame)"
    spd = steps["spd_up_1"]
    assert spd["outcome"] == "INCONCLUSIVE" and spd["abstain_reason"].startswith("low confidence")
    assert spd["attempt"] == 2 and len(spd["attempts"]) == 1 and spd["attempts"][0]["attempt"] == 1
    assert [r["file"] for r in spd["recordings"]] == ["recordings/spd_up_1_a1.npz", "recordings/spd_up_1_a2.npz"]
    assert steps["alt_up_3"]["outcome"] == "ERROR" and "protective stop" in steps["alt_up_3"]["cause"]
    assert steps["alt_up_3"]["recording"]["file"] == "recordings/alt_up_3_a1.npz"  # the partial recording is kept
    assert steps["ab_max"]["outcome"] == "SKIPPED" and steps["ab_max"]["recording"] is None
    # the recording and its sha256 as the file really is; planning figures and timings kept
    rec_file = run_dir / steps["ab_lo"]["recording"]["file"]
    assert steps["ab_lo"]["recording"]["sha256"] == sha256_file(rec_file)
    assert steps["ab_lo"]["planning"] == {"path_length_rad": 1.0} and steps["ab_lo"]["timings"]["total_s"] == 2.5
    # the validator named its figure relative to the evidence folder: the record names it inside the run folder
    assert steps["ab_lo"]["evidence"]["figure"] == "evidence/ab_lo_a1.gradcam.png"
    assert [f["file"] for f in steps["ab_lo"]["evidence_files"]] == ["evidence/ab_lo_a1.gradcam.png"]
    assert set(build.inputs) == {"inputs/procedure.yaml", "inputs/cockpit.yaml"}
    assert rec["inputs"] == {"procedure": "inputs/procedure.yaml", "cockpit": "inputs/cockpit.yaml"}


def test_requirement_coverage_matrix(run_dir):
    rows = {r["id"]: r for r in build_record(run_dir).record["requirements"]}
    assert list(rows) == ["AB-01", "FCU-01", "LDG-01"]  # declared order
    assert rows["AB-01"]["steps"] == ["ab_lo", "ab_med", "ab_max"]
    assert rows["AB-01"]["outcomes"] == ["PASS", "FAIL", "SKIPPED"] and rows["AB-01"]["status"] == "FAIL"
    assert rows["FCU-01"]["status"] == "ERROR"
    assert rows["LDG-01"]["steps"] == [] and rows["LDG-01"]["status"] == "NOT COVERED"


def test_requirement_only_verified_when_every_step_passed():
    steps = [{"id": "a", "requirement": "R1", "outcome": "PASS"}, {"id": "b", "requirement": "R1", "outcome": "PASS"},
             {"id": "c", "requirement": "R2", "outcome": "PASS"},
             {"id": "d", "requirement": "R2", "outcome": "SKIPPED"},
             {"id": "e", "requirement": "R3", "outcome": "INCONCLUSIVE"}]
    rows = {r["id"]: r for r in coverage([{"id": "R1", "text": "t"}], steps)}
    assert rows["R1"]["status"] == "PASS" and rows["R2"]["status"] == "SKIPPED"
    assert rows["R3"]["status"] == "INCONCLUSIVE" and rows["R3"]["declared"] is False


@pytest.mark.parametrize("outcomes, complete, aborted, expected", [
    (["PASS", "PASS"], True, False, "PASS"),
    (["PASS", "INCONCLUSIVE"], True, False, "INCONCLUSIVE"),
    (["PASS", "FAIL", "INCONCLUSIVE"], True, False, "FAIL"),
    (["FAIL", "ERROR"], True, True, "ERROR"),
    (["PASS", "SKIPPED"], True, False, "ERROR"),  # something did not run: never a PASS
    (["PASS", "PASS"], True, True, "ERROR"),
    ([], True, False, "INCONCLUSIVE"),
    (["PASS"], False, False, "INCOMPLETE"),
])
def test_run_outcome_is_never_pass_unless_everything_passed(outcomes, complete, aborted, expected):
    assert run_outcome(outcomes, complete=complete, aborted=aborted) == expected


def test_killed_run_gives_an_incomplete_record(tmp_path):
    work = make_run(tmp_path / "work" / "r0000002", run_id="r0000002", finished=False, stop_after=2)
    rec = build_record(work).record
    assert rec["complete"] is False and rec["outcome"] == "INCOMPLETE"
    assert "run_finished" in rec["incomplete_reason"] and rec["exit_code"] is None
    steps = by_id(rec)
    assert steps["ab_lo"]["outcome"] == "PASS" and steps["ab_med"]["outcome"] == "FAIL"
    assert steps["spd_up_1"]["outcome"] == "ERROR"  # started, no result: interrupted during it
    assert "ended during this step" in steps["spd_up_1"]["cause"]
    assert steps["alt_up_3"]["outcome"] == steps["ab_max"]["outcome"] == "SKIPPED"
    assert "not run" in steps["ab_max"]["cause"]
    assert rec["summary"]["PASS"] == 1 and rec["summary"]["SKIPPED"] == 2


def test_torn_last_line_is_reported_and_the_rest_kept(tmp_path):
    work = make_run(tmp_path / "work" / "r0000003", finished=False, stop_after=1)
    with open(work / RUNLOG_NAME, "ab") as fh:
        fh.write(b'{"event": "step_finished", "seq": 99, "ti')
    rec = build_record(work).record
    assert any("torn last line" in p for p in rec["problems"])
    assert by_id(rec)["ab_lo"]["outcome"] == "PASS"


def test_changed_recording_and_escaping_evidence_are_problems_not_archived(tmp_path):
    work = make_run(tmp_path / "work" / "r0000004")
    # a recording altered after the run log recorded its hash
    path = work / "recordings" / "ab_med_a1.npz"
    path.write_bytes(path.read_bytes() + b"\0")
    # evidence names that try to leave the run folder
    lines = (work / RUNLOG_NAME).read_text().splitlines()
    events = [json.loads(x) for x in lines]
    outside = tmp_path / "secret.png"
    outside.write_bytes(b"\x89PNG\r\n\x1a\nsecret")
    for e in events:
        if e["event"] == "step_finished" and e["step_id"] == "ab_lo":
            e["result"]["evidence"] = {"figure": str(outside), "other": "../../secret.png", "note": "ratio 3/4"}
        if e["event"] == "recording_saved" and e["step_id"] == "alt_up_3":
            e["file"] = "/etc/passwd"
    (work / RUNLOG_NAME).write_text("".join(json.dumps(e) + "\n" for e in events))
    rec = build_record(work).record
    problems = "\n".join(rec["problems"])
    assert "ab_med_a1.npz does not have the sha256 the run log recorded" in problems
    assert "outside the run folder" in problems and "'..'" in problems and "absolute path" in problems
    ab_lo = by_id(rec)["ab_lo"]
    assert ab_lo["evidence_files"] == [] and ab_lo["evidence"] == {"figure": None, "other": None, "note": "ratio 3/4"}
    assert all(r["file"] != "/etc/passwd" for r in by_id(rec)["alt_up_3"]["recordings"])


def test_changed_procedure_file_is_not_archived_as_the_one_run(tmp_path):
    work = make_run(tmp_path / "work" / "r0000005")
    proc = tmp_path / "work" / f"{PROCEDURE_ID}.yaml"
    proc.write_text(proc.read_text() + "# edited after the run\n")
    build = build_record(work)
    assert "inputs/procedure.yaml" not in build.inputs and build.record["inputs"]["procedure"] is None
    assert any("has changed since the run" in p for p in build.record["problems"])


def test_record_is_deterministic_apart_from_its_compile_time(run_dir):
    a, b = build_record(run_dir).record, build_record(run_dir).record
    a.pop("compiled"), b.pop("compiled")
    assert a == b
