"""`arto-exec reports ...` as a user runs it, and `revalidate` confirming (or refuting) archived verdicts."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
from test_report_support import MODEL_SHA, ThresholdValidator, make_run, plugins_with_validator

import arto_exec.plugins
from arto_exec.cli import main
from arto_exec.errors import InputError
from arto_exec.report import compile_run, revalidate_run, scan_runs
from arto_exec.report.record_schema import RECORD_SCHEMA


@pytest.fixture(scope="module")
def pristine(tmp_path_factory) -> Path:
    """Three runs: a full one (ERROR), a short one of another procedure (FAIL) and a killed one (INCOMPLETE)."""
    archive = tmp_path_factory.mktemp("cli") / "reports"
    plugins = plugins_with_validator()
    for rid, kw in (("full0001", {}), ("short002", {"stop_after": 2, "procedure_id": "fcu_only"}),
                    ("killed03", {"stop_after": 1, "finished": False})):
        compile_run(make_run(archive / ".incomplete" / rid, run_id=rid, **kw), archive, plugins=plugins)
    return archive


@pytest.fixture
def archive(pristine, tmp_path, monkeypatch) -> Path:
    shutil.copytree(pristine, tmp_path / "reports")
    monkeypatch.setattr(arto_exec.plugins, "_default", plugins_with_validator())  # what `main` uses
    return tmp_path / "reports"


def cli(capsys, *args: str) -> tuple[int, str, str]:
    code = main(["reports", *args])
    out = capsys.readouterr()
    return code, out.out, out.err


def test_list_filters_by_procedure_outcome_and_date(archive, capsys):
    code, out, _ = cli(capsys, "list", "--archive", str(archive), "--json")
    rows = json.loads(out)
    assert code == 0 and [r["run_id"] for r in rows] == ["full0001", "short002", "killed03"]
    assert [r["outcome"] for r in rows] == ["ERROR", "FAIL", "INCOMPLETE"]
    assert [r["sequence"] for r in rows] == [1, 2, 3]
    _, out, _ = cli(capsys, "list", "--archive", str(archive), "--json", "--procedure", "fcu_only")
    assert [r["run_id"] for r in json.loads(out)] == ["short002"]
    _, out, _ = cli(capsys, "list", "--archive", str(archive), "--json", "--outcome", "incomplete")
    assert [r["run_id"] for r in json.loads(out)] == ["killed03"]
    _, out, _ = cli(capsys, "list", "--archive", str(archive), "--json", "--since", "2000-01-01")
    assert len(json.loads(out)) == 3
    _, out, _ = cli(capsys, "list", "--archive", str(archive), "--json", "--since", "2999-01-01T00:00:00+02:00")
    assert json.loads(out) == []
    code, out, _ = cli(capsys, "list", "--archive", str(archive))
    assert code == 0 and "full0001" in out and "INCOMPLETE" in out
    assert cli(capsys, "list", "--archive", str(archive), "--since", "yesterday")[0] == 2
    code, _, err = cli(capsys, "list", "--archive", str(archive / "nope"))
    assert code == 2 and "no such archive folder" in err


def test_show_by_short_id_prints_the_verdicts(archive, capsys):
    code, out, _ = cli(capsys, "show", "full", "--archive", str(archive))
    assert code == 0 and "outcome ERROR" in out and "ab_med" in out and "not pressed" in out
    code, out, _ = cli(capsys, "show", "short002", "--archive", str(archive), "--json")
    rec = json.loads(out)
    assert code == 0 and rec["run_id"] == "short002" and rec["procedure"]["id"] == "fcu_only"
    code, _, err = cli(capsys, "show", "../../etc", "--archive", str(archive))
    assert code == 2 and "no run '../../etc'" in err


def test_verify_exit_codes(archive, capsys):
    code, out, _ = cli(capsys, "verify", "--archive", str(archive))
    assert code == 0 and "OK: 3 run(s) verified (0 signed), chain intact; head " in out
    assert "note:" in out and "incomplete run" in out
    run = next(r for r in scan_runs(archive) if r.manifest["run_id"] == "short002")
    (run.path / "recordings" / "ab_lo_a1.npz").write_bytes(b"tampered")
    code, out, err = cli(capsys, "verify", "--archive", str(archive))
    assert code == 1 and f"PROBLEM: {run.name}: file changed: recordings/ab_lo_a1.npz" in out and "FAILED" in err
    assert cli(capsys, "verify", "full0001", "--archive", str(archive))[0] == 0  # not involved
    assert cli(capsys, "verify", "short002", "--archive", str(archive))[0] == 1


def test_signed_archive_through_the_cli(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(arto_exec.plugins, "_default", plugins_with_validator())
    key = tmp_path / "station.key"
    code, out, _ = cli(capsys, "keygen", str(key))
    assert code == 0 and key.exists() and (key.stat().st_mode & 0o777) == 0o600 and "key id" in out
    assert cli(capsys, "keygen", str(key))[0] == 2  # never overwrites a key
    archive = tmp_path / "reports"
    make_run(archive / ".incomplete" / "s1", run_id="s1", finished=False, stop_after=1)
    code, out, _ = cli(capsys, "recover", "--archive", str(archive), "--sign-key", str(key))
    assert code == 0 and "1 run(s) recovered" in out
    code, out, _ = cli(capsys, "verify", "--archive", str(archive), "--trusted-key", f"{key}.pub")
    assert code == 0 and "(1 signed)" in out
    other = tmp_path / "other.key"
    cli(capsys, "keygen", str(other))
    code, out, _ = cli(capsys, "verify", "--archive", str(archive), "--trusted-key", f"{other}.pub")
    assert code == 1 and "not one of the trusted keys" in out


def test_export_every_format(archive, capsys, tmp_path):
    run = next(r for r in scan_runs(archive) if r.manifest["run_id"] == "full0001")
    for fmt, name in (("html", "report.html"), ("junit", "junit.xml"), ("atml", "atml.xml"), ("json", "record.json")):
        out = tmp_path / f"out.{fmt}"
        assert cli(capsys, "export", "full0001", "--format", fmt, "--out", str(out), "--archive", str(archive))[0] == 0
        assert out.read_bytes() == (run.path / name).read_bytes()
    code, out, _ = cli(capsys, "export", "full0001", "--format", "json", "--archive", str(archive))
    assert code == 0 and json.loads(out)["run_id"] == "full0001"
    (run.path / "report.html").write_text("<html>all green</html>")
    code, _, err = cli(capsys, "export", "full0001", "--format", "html", "--archive", str(archive))
    assert code == 2 and "does not verify, not exported: " in err and "report.html" in err


def test_export_renders_a_format_the_run_was_archived_without(tmp_path):
    from arto_exec.plugins import Plugins
    from arto_exec.report.export import export_report

    plugins = Plugins(disabled=["arto_exec.report.writers"])
    plugins.register(arto_exec.report.writers, "writers_installed_later")  # installed after the run was archived
    archive = tmp_path / "reports"
    compile_run(make_run(archive / ".incomplete" / "r1", run_id="r1"), archive, plugins=Plugins(
        disabled=["arto_exec.report.writers"]))
    page = export_report(archive, "r1", "html", plugins=plugins)
    assert page.startswith(b"<!DOCTYPE html>") and b"ab_med" in page
    assert not (scan_runs(archive)[0].path / "report.html").exists()  # the archive itself is left as it was


def test_schema_subcommand_prints_the_record_schema(capsys):
    code, out, _ = cli(capsys, "schema")
    assert code == 0 and json.loads(out) == RECORD_SCHEMA


# ---- revalidate ---------------------------------------------------------------------------------------------------
def test_revalidate_confirms_identical_verdicts(archive, capsys):
    report = revalidate_run(archive, "full0001", plugins=plugins_with_validator())
    assert report.ok and report.problems == []
    assert [(c.step_id, c.attempt) for c in report.checks] == [("ab_lo", 1), ("ab_med", 1), ("spd_up_1", 1),
                                                                ("spd_up_1", 2)]
    assert all(c.same for c in report.checks)
    assert report.checks[1].now == {"class_index": 0, "confidence": report.checks[1].recorded["confidence"],
                                    "abstain_reason": None}
    code, out, _ = cli(capsys, "revalidate", "full0001", "--archive", str(archive))
    assert code == 0 and "OK: 4 of 4 verdict(s) identical" in out


def test_revalidate_refuses_another_model(archive):
    report = revalidate_run(archive, "full0001", plugins=plugins_with_validator(sha256="6" * 64))
    assert not report.ok and report.checks == []
    assert f"model of button differs from the run's: archived sha256 {MODEL_SHA}, installed {'6' * 64}" in \
        "\n".join(report.problems)


def test_revalidate_reports_a_verdict_that_changed(archive, capsys, monkeypatch):
    # same model hash, different behaviour (what non-determinism or a swapped file behind the hash would give)
    monkeypatch.setattr(ThresholdValidator, "validate", lambda self, rec, **kw: __import__(
        "arto_exec.runinfo", fromlist=["Verdict"]).Verdict(1, "actuated", 0.97, model=self.info()))
    report = revalidate_run(archive, "full0001", plugins=plugins_with_validator())
    assert not report.ok
    diffs = {(c.step_id, c.attempt): c.differences for c in report.checks}
    assert diffs[("ab_lo", 1)] == [f"confidence {report.checks[0].recorded['confidence']} -> 0.97"]
    assert diffs[("ab_med", 1)][0] == "class 0 -> 1"
    assert diffs[("spd_up_1", 2)][:2] == ["class None -> 1", "abstention 'low confidence (0.58 < 0.80)' -> None"]
    code, out, _ = cli(capsys, "revalidate", "full0001", "--archive", str(archive))
    assert code == 1 and "ab_med (attempt 1): DIFFERENT: class 0 -> 1" in out


def test_revalidate_refuses_a_run_that_does_not_verify(archive):
    run = next(r for r in scan_runs(archive) if r.manifest["run_id"] == "full0001")
    (run.path / "recordings" / "ab_med_a1.npz").write_bytes(b"forged")
    report = revalidate_run(archive, "full0001", plugins=plugins_with_validator())
    assert not report.ok and report.checks == []
    assert "the archived run does not verify" in report.problems[0] and "ab_med_a1.npz" in report.problems[0]
    with pytest.raises(InputError):
        revalidate_run(archive, "nope", plugins=plugins_with_validator())
