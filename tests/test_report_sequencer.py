"""One run through the real sequencer into the archive: record, verify and revalidate agree with what it did.

The robot, planner and validator are the sequencer tests' doubles (``test_sequencer``); the rest is real.
"""

from __future__ import annotations

import json

from test_sequencer import THREE, ScriptedValidator, ValidatorPlugin, rocker_plugin, run  # noqa: F401 (fixture)

from arto_exec.plugins import Plugins
from arto_exec.report import compile_run, revalidate_run, verify_archive


def scripted(answers) -> Plugins:
    plugins = Plugins()
    plugins.register(ValidatorPlugin(ScriptedValidator(answers)), "scripted_validator")
    return plugins


def test_sequencer_run_is_archived_verified_and_revalidated(rocker_plugin, tmp_path):  # noqa: F811
    out, _, results = run(tmp_path, THREE, answers={"s2": [0]})
    archive = tmp_path / "reports"
    final = compile_run(out.work_dir, archive, plugins=scripted({"s2": [0]}))
    assert not out.work_dir.exists() and final.parent == archive
    rec = json.loads((final / "record.json").read_text())
    assert rec["run_id"] == out.run_id and rec["complete"] and rec["problems"] == []
    assert rec["exit_code"] == out.exit_code == 1 and rec["outcome"] == "FAIL"
    assert [(s["id"], s["outcome"], s["class_index"]) for s in rec["steps"]] == [
        ("s1", "PASS", 1), ("s2", "FAIL", 0), ("s3", "PASS", 1)]
    assert rec["steps"][1]["cause"] == results["s2"].cause == "not rocked"
    assert [s["component_type"] for s in rec["steps"]] == ["rocker"] * 3
    assert rec["steps"][0]["recording"]["sha256"] == results["s1"].recording_sha256
    assert rec["requirements"][0]["status"] == "FAIL" and rec["inputs"]["cockpit"] == "inputs/cockpit.yaml"
    assert rec["station"]["backend"] == "scripted" and rec["station"]["software"] == "arto-exec"
    assert verify_archive(archive).ok
    report = revalidate_run(archive, out.run_id, plugins=scripted({"s2": [0]}))
    assert report.ok and [c.step_id for c in report.checks] == ["s1", "s2", "s3"]
    assert not revalidate_run(archive, out.run_id, plugins=scripted({})).ok  # s2 would now PASS: refuted
