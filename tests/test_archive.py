"""The archive: compiling runs into it, and `verify` catching every kind of tampering with a message naming it."""

from __future__ import annotations

import base64
import fcntl
import json
import os
import shutil
from pathlib import Path

import pytest
from test_report_support import make_run, plugins_with_validator

from arto_exec.errors import InputError
from arto_exec.plugins import Plugins, hookimpl
from arto_exec.report import compile_incomplete, compile_run, scan_runs, verify_archive
from arto_exec.report.manifest import HEAD_NAME, MANIFEST_NAME, SIGNATURE_NAME, canonical, parse_manifest, sha256
from arto_exec.report.signing import generate_key, load_private_key, load_public_key, sign

RUNS = 3


def build_archive(root: Path, *, key: Path | None = None, runs: int = RUNS) -> tuple[Path, list[Path]]:
    archive = root / "reports"
    plugins = plugins_with_validator()
    paths = []
    for i in range(runs):
        rid = f"r{i + 1:07d}"
        work = make_run(archive / ".incomplete" / rid, run_id=rid, seed=i,
                        figure_steps=("ab_lo", "ab_med", "spd_up_1"))
        paths.append(compile_run(work, archive, plugins=plugins, signing_key=key))
    return archive, paths


@pytest.fixture(scope="module")
def pristine(tmp_path_factory) -> Path:
    return build_archive(tmp_path_factory.mktemp("pristine"))[0]


@pytest.fixture(scope="module")
def pristine_signed(tmp_path_factory) -> tuple[Path, Path]:
    root = tmp_path_factory.mktemp("signed")
    key, _ = generate_key(root / "station.key")
    return build_archive(root, key=key)[0], key


@pytest.fixture
def archive(pristine, tmp_path) -> Path:
    shutil.copytree(pristine, tmp_path / "reports")
    return tmp_path / "reports"


@pytest.fixture
def signed(pristine_signed, tmp_path) -> tuple[Path, Path]:
    shutil.copytree(pristine_signed[0], tmp_path / "reports")
    return tmp_path / "reports", pristine_signed[1]


def run_dirs(archive: Path) -> list[Path]:
    """Run folders in chain order."""
    return [r.path for r in sorted(scan_runs(archive), key=lambda r: r.manifest["sequence"])]


def problems(archive: Path, run: str | None = None, **kw) -> str:
    report = verify_archive(archive, run, **kw)
    assert not report.ok, "verify found nothing wrong"
    return "\n".join(report.problems)


# ---- compiling ----------------------------------------------------------------------------------------------------
def test_compiled_runs_form_a_verified_chain(archive):
    runs = run_dirs(archive)
    assert len(runs) == RUNS and not (archive / ".incomplete" / "r0000001").exists()  # working folder moved in
    first = runs[0]
    name_time, proc, short = first.name.split("_", 1)[0], "demo_autobrake", "r0000001"
    assert len(name_time) == 16 and name_time.endswith("Z") and first.name == f"{name_time}_{proc}_{short}"
    files = {p.relative_to(first).as_posix() for p in first.rglob("*") if p.is_file()}
    assert {"record.json", "report.html", "junit.xml", "atml.xml", "runlog.jsonl", MANIFEST_NAME,
            "inputs/procedure.yaml", "inputs/cockpit.yaml", "recordings/ab_lo_a1.npz",
            "evidence/ab_lo_a1.gradcam.png"} <= files
    manifests = [parse_manifest((r / MANIFEST_NAME).read_bytes()) for r in runs]
    assert [m["sequence"] for m in manifests] == [1, 2, 3] and manifests[0]["previous"] is None
    for before, m in zip(runs, manifests[1:]):
        assert m["previous"] == {"run": before.name, "sequence": manifests[runs.index(before)]["sequence"],
                                 "manifest_sha256": sha256((before / MANIFEST_NAME).read_bytes())}
    assert set(manifests[0]["files"]) == files - {MANIFEST_NAME}
    assert manifests[0]["reports"] == {"json": "record.json", "html": "report.html", "junit": "junit.xml",
                                       "atml": "atml.xml"}
    head = json.loads((archive / HEAD_NAME).read_text())
    assert head == {"run": runs[-1].name, "sequence": 3, "manifest_sha256": sha256((runs[-1] / MANIFEST_NAME)
                                                                                  .read_bytes())}
    report = verify_archive(archive)
    assert report.ok and report.problems == [] and len(report.runs) == RUNS
    assert all(c.complete and c.outcome == "ERROR" for c in report.runs)


def test_compiling_the_same_run_twice_archives_it_once(tmp_path):
    archive = tmp_path / "reports"
    work = make_run(archive / ".incomplete" / "r0000001")
    copy = tmp_path / "copy"
    shutil.copytree(work, copy)  # what a crash between the rename and removing the working folder leaves
    plugins = plugins_with_validator()
    first = compile_run(work, archive, plugins=plugins)
    again = compile_run(copy, archive, plugins=plugins)
    assert again == first and len(scan_runs(archive)) == 1 and not copy.exists()
    assert verify_archive(archive).ok


def test_a_failing_writer_costs_the_run_no_archive_and_is_reported(tmp_path, caplog):
    class Broken:
        name, suffix = "broken", ".txt"

        def write(self, record, run_dir):
            raise RuntimeError("disk quota")

    class Escaping:
        name, suffix = "escaping", ".txt"

        def write(self, record, run_dir):
            out = Path(run_dir).parents[2] / "escaped.txt"  # beside the archive
            out.write_text("x")
            return out

    class Writers:
        @hookimpl
        def arto_report_writers(self):
            return [Broken(), Escaping()]

    plugins = plugins_with_validator()
    plugins.register(Writers(), "bad_writers")
    archive = tmp_path / "reports"
    final = compile_run(make_run(archive / ".incomplete" / "r1"), archive, plugins=plugins)
    m = parse_manifest((final / MANIFEST_NAME).read_bytes())
    assert m["writer_errors"]["broken"] == "RuntimeError: disk quota"
    assert "not a file in the run folder" in m["writer_errors"]["escaping"] and "escaping" not in m["reports"]
    assert "report.html" in m["files"] and "escaped.txt" not in m["files"]
    report = verify_archive(archive)
    assert report.ok and any("report writer broken failed" in n for n in report.notes)
    assert "report writer broken failed" in caplog.text


def test_symlink_in_working_folder_is_not_followed_into_the_archive(tmp_path):
    archive = tmp_path / "reports"
    work = make_run(archive / ".incomplete" / "r1")
    secret = tmp_path / "secret.txt"
    secret.write_text("station password")
    os.symlink(secret, work / "evidence" / "leak.txt")
    final = compile_run(work, archive, plugins=plugins_with_validator())
    assert not (final / "evidence" / "leak.txt").exists()
    record = json.loads((final / "record.json").read_text())
    assert any("evidence/leak.txt is not a regular file" in p for p in record["problems"])


def test_compile_incomplete_archives_crashed_runs_and_leaves_live_ones(tmp_path):
    archive = tmp_path / "reports"
    make_run(archive / ".incomplete" / "crashed", run_id="crashed", finished=False, stop_after=2)
    live = make_run(archive / ".incomplete" / "live", run_id="live", finished=False, stop_after=1)
    (archive / ".incomplete" / "no_log").mkdir()
    with open(live / "runlog.jsonl", "a") as fh:
        fcntl.flock(fh.fileno(), fcntl.LOCK_EX)  # what a live run holds
        done = compile_incomplete(archive, plugins=plugins_with_validator())
    assert [p.name.rsplit("_", 1)[-1] for p in done] == ["crashed"]
    assert live.exists() and (archive / ".incomplete" / "no_log").exists()
    record = json.loads((done[0] / "record.json").read_text())
    assert record["complete"] is False and record["outcome"] == "INCOMPLETE"
    report = verify_archive(archive)
    assert report.ok and any("incomplete run" in n for n in report.notes)
    assert report.runs[0].complete is False


def test_compile_refuses_a_folder_without_run_log(tmp_path):
    with pytest.raises(InputError, match="not a run folder"):
        compile_run(tmp_path, tmp_path / "reports", plugins=Plugins())


# ---- tampering ----------------------------------------------------------------------------------------------------
def _archive_files(archive: Path) -> list[Path]:
    return sorted(p for p in archive.rglob("*") if p.is_file() and not any(
        part.startswith(".") for part in p.relative_to(archive).parts))


@pytest.mark.parametrize("fixture", ["archive", "signed"])
def test_flipping_any_byte_of_any_archived_file_is_detected(fixture, request):
    archive = request.getfixturevalue(fixture)
    archive = archive[0] if isinstance(archive, tuple) else archive
    files = _archive_files(archive)
    assert any(p.name == SIGNATURE_NAME for p in files) == (fixture == "signed")
    for path in files:
        original = path.read_bytes()
        rel = path.relative_to(archive)
        for pos in sorted({0, len(original) // 2, len(original) - 1}):
            for mask in (0xFF, 0x01):
                data = bytearray(original)
                data[pos] ^= mask
                path.write_bytes(bytes(data))
                found = problems(archive)
                if rel.as_posix() == HEAD_NAME:
                    assert HEAD_NAME in found, (rel, pos)
                else:
                    run, name = rel.parts[0], "/".join(rel.parts[1:])
                    assert any(run in line and name in line for line in found.splitlines()), (rel, pos, found)
        path.write_bytes(original)
    assert verify_archive(archive).ok


def test_deleting_any_file_is_detected(archive):
    for path in _archive_files(archive):
        original = path.read_bytes()
        path.unlink()
        found = problems(archive)
        rel = path.relative_to(archive)
        if rel.as_posix() == HEAD_NAME:
            assert f"{HEAD_NAME} missing" in found
        elif path.name == MANIFEST_NAME:
            assert f"{rel.parts[0]}: no MANIFEST" in found
        else:
            assert f"{rel.parts[0]}: file missing: {'/'.join(rel.parts[1:])}" in found
        path.write_bytes(original)
    assert verify_archive(archive).ok


def test_adding_a_file_is_detected(archive):
    run = run_dirs(archive)[1]
    (run / "evidence" / "extra.png").write_bytes(b"\x89PNG\r\n\x1a\n")
    assert f"{run.name}: file not in the MANIFEST (added): evidence/extra.png" in problems(archive)
    (run / "evidence" / "extra.png").unlink()
    (archive / "notes.txt").write_text("x")
    assert "notes.txt: a file in the archive that belongs to no run" in problems(archive)
    (archive / "notes.txt").unlink()
    os.symlink("/etc/hostname", run / "recordings" / "link.npz")
    assert f"{run.name}: recordings/link.npz is a symbolic link or special file" in problems(archive)


@pytest.mark.parametrize("which", [0, 1, 2])
def test_deleting_a_whole_run_is_detected(archive, which):
    gone = run_dirs(archive)[which]
    shutil.rmtree(gone)
    found = problems(archive)
    assert f"run '{gone.name}' (sequence {which + 1}) is missing from the archive" in found


def test_swapping_run_folders_is_detected(archive):
    a, b, _ = run_dirs(archive)
    tmp = archive / "swap"
    a.rename(tmp)
    b.rename(a)
    tmp.rename(b)
    found = problems(archive)
    assert f"{a.name}: folder is named {a.name!r} but its MANIFEST says {b.name!r}" in found
    assert f"{b.name}: folder is named {b.name!r} but its MANIFEST says {a.name!r}" in found


def test_renumbering_runs_in_their_manifests_is_detected(archive):
    _, b, c = run_dirs(archive)
    for run, seq in ((b, 3), (c, 2)):  # an editor swapping the order of two runs
        m = parse_manifest((run / MANIFEST_NAME).read_bytes())
        m["sequence"] = seq
        (run / MANIFEST_NAME).write_bytes(canonical(m))
    found = problems(archive)
    assert "chain broken between" in found or "runs renamed or reordered" in found
    assert c.name in found and b.name in found


def test_rewriting_a_past_run_consistently_still_breaks_the_chain(archive):
    a, b, _ = run_dirs(archive)
    record = a / "record.json"
    rec = json.loads(record.read_text())
    rec["steps"][1]["outcome"] = "PASS"  # turn the FAIL into a PASS and fix the MANIFEST to match
    record.write_text(json.dumps(rec))
    m = parse_manifest((a / MANIFEST_NAME).read_bytes())
    m["files"]["record.json"] = {"sha256": sha256(record.read_bytes()), "size": record.stat().st_size}
    (a / MANIFEST_NAME).write_bytes(canonical(m))
    found = problems(archive)
    assert f"chain broken between {a.name} (sequence 1) and {b.name} (sequence 2)" in found


def test_rolling_head_back_after_deleting_the_newest_run_is_detected_only_by_an_anchor(archive):
    a, b, c = run_dirs(archive)
    head_before = verify_archive(archive).head
    shutil.rmtree(c)
    (archive / HEAD_NAME).write_bytes(canonical({"run": b.name, "sequence": 2,
                                                 "manifest_sha256": sha256((b / MANIFEST_NAME).read_bytes())}))
    report = verify_archive(archive)
    # indistinguishable from an archive that never had run 3: the published head hash is the anchor
    assert report.ok and report.head != head_before


def test_unsafe_names_in_a_manifest_are_rejected(archive):
    c = run_dirs(archive)[-1]
    m = parse_manifest((c / MANIFEST_NAME).read_bytes())
    m["files"]["../../etc/passwd"] = {"sha256": "0" * 64, "size": 1}
    m["files"]["/etc/hostname"] = {"sha256": "0" * 64, "size": 1}
    data = canonical(m)
    (c / MANIFEST_NAME).write_bytes(data)
    (archive / HEAD_NAME).write_bytes(canonical({"run": c.name, "sequence": 3, "manifest_sha256": sha256(data)}))
    found = problems(archive)
    assert "MANIFEST lists an unsafe file name: '../../etc/passwd'" in found
    assert "MANIFEST lists an unsafe file name: '/etc/hostname' is an absolute path" in found


def test_verify_one_run_checks_it_and_its_links(archive):
    a, b, c = run_dirs(archive)
    assert verify_archive(archive, b.name).ok
    (c / "report.html").write_bytes(b"<html>forged</html>")
    assert verify_archive(archive, a.name).ok  # run 3 is not involved with run 1
    assert f"{c.name}: file changed: report.html" in problems(archive, c.name.rsplit("_", 1)[-1])
    with pytest.raises(InputError, match="no run"):
        verify_archive(archive, "nope")


# ---- signatures ---------------------------------------------------------------------------------------------------
def test_signed_archive_verifies_against_the_station_key(signed, tmp_path):
    archive, key = signed
    pub = load_public_key(Path(str(key) + ".pub"))
    report = verify_archive(archive, trusted_keys=[pub])
    assert report.ok and all(c.signed_by for c in report.runs)
    other, _ = generate_key(tmp_path / "other.key")
    found = problems(archive, trusted_keys=[load_public_key(other)])
    assert found.count("which is not one of the trusted keys") == RUNS


def test_forged_signature_is_detected(signed, tmp_path):
    archive, _ = signed
    c = run_dirs(archive)[-1]
    forger, _ = generate_key(tmp_path / "forger.key")
    data = (c / MANIFEST_NAME).read_bytes()
    (c / SIGNATURE_NAME).write_bytes(sign(load_private_key(forger), data))  # right MANIFEST, wrong key
    assert f"{c.name}: {SIGNATURE_NAME}: signature does not match the MANIFEST" in problems(archive)


def test_resigning_with_another_key_is_caught_by_the_trusted_key(signed, tmp_path):
    archive, key = signed
    c = run_dirs(archive)[-1]
    forger = load_private_key(generate_key(tmp_path / "forger.key")[0])
    (c / "report.html").write_bytes(b"<html>all PASS</html>")
    m = parse_manifest((c / MANIFEST_NAME).read_bytes())
    m["files"]["report.html"] = {"sha256": sha256(b"<html>all PASS</html>"), "size": 21}
    raw = forger.public_key().public_bytes_raw()
    from arto_exec.report.signing import key_id

    m["signature"] = {"algorithm": "Ed25519", "key_id": key_id(raw), "public_key": base64.b64encode(raw).decode()}
    data = canonical(m)
    (c / MANIFEST_NAME).write_bytes(data)
    (c / SIGNATURE_NAME).write_bytes(sign(forger, data))
    (archive / HEAD_NAME).write_bytes(canonical({"run": c.name, "sequence": 3, "manifest_sha256": sha256(data)}))
    assert verify_archive(archive).ok  # self-consistent without a trust anchor ...
    trusted = load_public_key(Path(str(key) + ".pub"))
    assert f"{c.name}: signed by key {key_id(raw)}, which is not one of the trusted keys" in problems(
        archive, trusted_keys=[trusted])  # ... but not signed by the station


def test_removed_signature_is_detected(signed):
    archive, key = signed
    b = run_dirs(archive)[1]
    (b / SIGNATURE_NAME).unlink()
    assert f"{b.name}: {SIGNATURE_NAME} missing, though the MANIFEST declares a signature" in problems(archive)
    m = parse_manifest((b / MANIFEST_NAME).read_bytes())
    m["signature"] = None
    (b / MANIFEST_NAME).write_bytes(canonical(m))
    found = problems(archive, trusted_keys=[load_public_key(key)])
    assert f"{b.name}: not signed, but trusted keys were given" in found and "chain broken" in found


def test_a_new_run_reusing_an_old_run_id_is_archived_not_mistaken_for_it(tmp_path):
    archive = tmp_path / "reports"
    plugins = plugins_with_validator()
    first = compile_run(make_run(archive / ".incomplete" / "a", run_id="same0001", seed=1), archive, plugins=plugins)
    second = compile_run(make_run(archive / ".incomplete" / "b", run_id="same0001", seed=2), archive,
                         plugins=plugins)
    assert second != first and len(scan_runs(archive)) == 2 and verify_archive(archive).ok


def test_archiving_after_head_was_deleted_says_so_in_the_new_record(archive):
    (archive / HEAD_NAME).unlink()
    assert f"{HEAD_NAME} missing" in problems(archive)
    work = make_run(archive / ".incomplete" / "r9", run_id="r9")
    final = compile_run(work, archive, plugins=plugins_with_validator())
    record = json.loads((final / "record.json").read_text())
    assert any("HEAD was missing when this run was archived" in p for p in record["problems"])
    assert parse_manifest((final / MANIFEST_NAME).read_bytes())["sequence"] == RUNS + 1
