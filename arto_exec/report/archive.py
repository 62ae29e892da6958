"""The run archive: one folder per run, written under a temporary name and renamed into place when complete.

Layout of ``<archive>/``::

    .incomplete/<run_id>/      working folders of runs in progress (the sequencer writes there)
    .staging/<name>/           a run being archived (never a run: only a rename makes it one)
    .lock                      held while a run joins the chain
    HEAD                       the last run of the hash chain
    <UTC time>_<procedure>_<short id>/
        record.json  report.html  junit.xml  atml.xml  runlog.jsonl  recordings/  evidence/  inputs/
        MANIFEST  [MANIFEST.sig]

Every file is fsynced, then the MANIFEST, then the folders, before the rename; the archive folder is fsynced after
it. A process killed at any point leaves either no run folder or a complete one, and its working folder stays in
``.incomplete`` until ``compile_incomplete`` archives it (marked incomplete when its run log never finished).
"""

from __future__ import annotations

import fcntl
import json
import logging
import os
import shutil
from contextlib import contextmanager
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path
from typing import Any, Iterator

from ..errors import InputError
from ..recording import sha256_file
from ..runlog import RUNLOG_NAME, utc_now
from . import signing
from .manifest import (
    HEAD_NAME,
    MANIFEST_NAME,
    SIGNATURE_NAME,
    canonical,
    link_to,
    make_manifest,
    parse_head,
    parse_manifest,
    sha256,
)
from .record import RECORD_NAME, build_record, record_bytes
from .record_schema import SCHEMA_VERSION
from .safepath import UnsafePath, resolve_inside, safe_name, walk_files

log = logging.getLogger("arto_exec.report")

INCOMPLETE_DIR = ".incomplete"
STAGING_DIR = ".staging"
LOCK_NAME = ".lock"


@dataclass
class ArchivedRun:
    name: str
    path: Path
    manifest: dict[str, Any] | None  # None when the MANIFEST is missing or unreadable
    manifest_bytes: bytes | None
    error: str | None = None  # why the manifest could not be read


# ---- compiling a run --------------------------------------------------------------------------------------------
def compile_run(work_dir: Path, archive_dir: Path, *, plugins: Any, signing_key: Path | None = None) -> Path:
    """Archive a run's working folder: record, every report writer's output, MANIFEST (+ signature), chain link.

    Returns the archived run folder. The working folder is removed once the run is in place; if the run is
    already archived (a crash after the rename), the existing folder is returned.
    """
    work_dir, archive = Path(work_dir), Path(archive_dir)
    if not (work_dir / RUNLOG_NAME).is_file():
        raise InputError(f"{work_dir}: no {RUNLOG_NAME}; not a run folder")
    key = signing.load_private_key(signing_key) if signing_key is not None else None
    archive.mkdir(parents=True, exist_ok=True)
    build = build_record(work_dir)
    record = build.record
    files, odd = walk_files(work_dir)
    for name in odd:
        record["problems"].append(f"{name} is not a regular file (symbolic link?); not archived")
    with archive_lock(archive):
        runs = scan_runs(archive)
        done = _already_archived(runs, record["run_id"], work_dir)
        if done is not None:  # archived by a process that died before removing the working folder
            tip, _ = _chain_tip(archive, runs, [])
            if tip is not None and read_head(archive)[0] != tip:
                _write_head(archive, tip)  # it may also have died before writing HEAD
            shutil.rmtree(work_dir)
            return done.path
        _clear_staging(archive)
        previous, sequence = _chain_tip(archive, runs, record["problems"])
        name = _unique_name(archive, run_folder_name(record))
        staging = archive / STAGING_DIR / name
        reports, writer_errors = _stage(work_dir, files, build.inputs, record, plugins, staging)
        manifest = make_manifest(
            run=name, run_id=record["run_id"], sequence=sequence, previous=previous, created=utc_now(),
            files=_hash_and_sync(staging), reports=reports, writer_errors=writer_errors,
            public_key=signing.raw_public(key.public_key()) if key else None,
            key_id=signing.key_id(signing.raw_public(key.public_key())) if key else None)
        data = canonical(manifest)
        _write_durably(staging / MANIFEST_NAME, data)
        if key is not None:
            _write_durably(staging / SIGNATURE_NAME, signing.sign(key, data))
        _sync_dirs(staging)
        final = archive / name
        os.rename(staging, final)  # the one step that makes it a run
        _fsync_dir(archive)
        _fsync_dir(staging.parent)
        _write_head(archive, link_to(manifest, data))
    shutil.rmtree(work_dir)
    return final


def compile_incomplete(archive_dir: Path, *, plugins: Any = None, signing_key: Path | None = None) -> list[Path]:
    """Archive the working folders left in ``.incomplete`` by crashed runs (or crashed archiving).

    A folder whose run log another process holds locked (``fcntl.flock``, as a live run does) is left alone.
    ``plugins`` defaults to the process-wide plugin manager.
    """
    if plugins is None:
        from ..plugins import get_plugins

        plugins = get_plugins()
    root = Path(archive_dir) / INCOMPLETE_DIR
    out = []
    for work in sorted(root.iterdir()) if root.is_dir() else []:
        if work.is_symlink() or not work.is_dir() or not (work / RUNLOG_NAME).is_file():
            continue
        if _in_use(work / RUNLOG_NAME):
            continue
        out.append(compile_run(work, archive_dir, plugins=plugins, signing_key=signing_key))
    return out


def run_folder_name(record: dict[str, Any]) -> str:
    stamp = parse_utc(record.get("started")) or datetime.now(timezone.utc)
    return (f"{stamp.strftime('%Y%m%dT%H%M%SZ')}_{safe_name(record['procedure'].get('id'), max_len=48)}_"
            f"{safe_name(record['run_id'], max_len=16)}")


def _already_archived(runs: list[ArchivedRun], run_id: str, work_dir: Path) -> ArchivedRun | None:
    """The archived run this working folder already became: same run id *and* the same run log (short run ids
    can repeat over a long archive; a different run must never be mistaken for it and its folder deleted)."""
    log_sha = None
    for r in runs:
        if r.manifest and r.manifest["run_id"] == run_id:
            log_sha = log_sha or sha256_file(work_dir / RUNLOG_NAME)
            if r.manifest["files"].get(RUNLOG_NAME, {}).get("sha256") == log_sha:
                return r
    return None


def _stage(work_dir: Path, files: list[str], inputs: dict[str, Path], record: dict[str, Any], plugins: Any,
           staging: Path) -> tuple[dict[str, str], dict[str, str]]:
    """Fill the staging folder: the working folder's files, the input copies, the record, the writers' outputs."""
    staging.mkdir(parents=True)
    for rel in files:
        _copy(work_dir / rel, staging / rel)
    for rel, src in inputs.items():
        _copy(src, staging / rel)
    (staging / RECORD_NAME).write_bytes(record_bytes(record))
    return _run_writers(plugins, record, staging)


def _run_writers(plugins: Any, record: dict[str, Any], staging: Path) -> tuple[dict[str, str], dict[str, str]]:
    """Run every registered writer. A failing writer must not cost the run its archive: the failure is kept in
    the MANIFEST (and shown by ``reports verify``/``list``) and logged."""
    reports: dict[str, str] = {}
    errors: dict[str, str] = {}
    for writer in plugins.report_writers():
        wname = str(getattr(writer, "name", type(writer).__name__))
        try:
            out = Path(writer.write(record, staging))
        except Exception as exc:  # noqa: BLE001 - see docstring
            errors[wname] = f"{type(exc).__name__}: {exc}"
        else:
            try:
                rel = out.absolute().relative_to(staging.absolute()).as_posix()
                resolve_inside(staging, rel)
                reports[wname] = rel
                continue
            except (ValueError, UnsafePath) as exc:
                errors[wname] = f"returned {out}, not a file in the run folder ({exc})"
        log.error("report writer %s failed for run %s: %s", wname, record["run_id"], errors[wname])
    return reports, errors


def _chain_tip(archive: Path, runs: list[ArchivedRun], problems: list[str]) -> tuple[dict[str, Any] | None, int]:
    """The link to the last run of the chain and the next sequence number.

    HEAD is the authority, so a deleted newest run is not silently replaced; a run archived after HEAD was last
    written (a crash between the rename and HEAD) is followed from it.
    """
    linked = [r for r in runs if r.manifest is not None]
    head_file = archive / HEAD_NAME
    tip = None
    if head_file.is_file() and not head_file.is_symlink():
        try:
            tip = parse_head(head_file.read_bytes())
        except ValueError as exc:
            problems.append(f"archive HEAD was unreadable when this run was archived ({exc}); chain continued "
                            "from the highest sequence found")
    if tip is None and linked:
        last = max(linked, key=lambda r: r.manifest["sequence"])
        tip = link_to(last.manifest, last.manifest_bytes)
        if not head_file.exists() and tip["sequence"] > 1:  # (a first run may die before writing HEAD)
            problems.append(f"archive HEAD was missing when this run was archived; chain continued from "
                            f"{last.name} (sequence {tip['sequence']})")
    while tip is not None:
        nxt = next((r for r in linked if r.manifest["sequence"] == tip["sequence"] + 1
                    and (r.manifest.get("previous") or {}).get("manifest_sha256") == tip["manifest_sha256"]), None)
        if nxt is None:
            break
        tip = link_to(nxt.manifest, nxt.manifest_bytes)
    return tip, 1 if tip is None else tip["sequence"] + 1


def _unique_name(archive: Path, name: str) -> str:
    candidate, n = name, 1
    while (archive / candidate).exists() or (archive / STAGING_DIR / candidate).exists():
        n += 1
        candidate = f"{name}-{n}"
    return candidate


def _clear_staging(archive: Path) -> None:
    """Leftovers of archiving that died before its rename (only ever touched under the archive lock)."""
    staging = archive / STAGING_DIR
    if staging.is_dir():
        for d in staging.iterdir():
            if d.is_dir() and not d.is_symlink():
                shutil.rmtree(d)
            else:
                d.unlink()


# ---- reading the archive ----------------------------------------------------------------------------------------
def scan_runs(archive_dir: Path) -> list[ArchivedRun]:
    """Every run folder (visible sub-folder) of the archive, with its manifest where readable, sorted by name."""
    archive = Path(archive_dir)
    if not archive.is_dir():
        raise InputError(f"{archive}: no such archive folder")
    runs = []
    for entry in sorted(archive.iterdir()):
        if entry.name.startswith(".") or entry.is_symlink() or not entry.is_dir():
            continue
        mpath = entry / MANIFEST_NAME
        if not mpath.is_file() or mpath.is_symlink():
            runs.append(ArchivedRun(entry.name, entry, None, None, "no MANIFEST (not a complete archived run)"))
            continue
        data = mpath.read_bytes()
        try:
            runs.append(ArchivedRun(entry.name, entry, parse_manifest(data), data))
        except ValueError as exc:
            runs.append(ArchivedRun(entry.name, entry, None, data, f"MANIFEST unreadable: {exc}"))
    return runs


def find_run(archive_dir: Path, ident: str) -> ArchivedRun:
    """A run by folder name, run id, or a unique prefix of either. The ID is only ever compared, never a path."""
    runs = scan_runs(archive_dir)
    exact = [r for r in runs if ident in (r.name, (r.manifest or {}).get("run_id"))]
    if len(exact) == 1:
        return exact[0]
    prefix = [r for r in runs if r.name.startswith(ident) or str((r.manifest or {}).get("run_id", "")).startswith(ident)
              or r.name.rsplit("_", 1)[-1].startswith(ident)]
    matches = exact or prefix
    if not matches:
        raise InputError(f"{archive_dir}: no run {ident!r} (see 'arto-exec reports list')")
    if len(matches) > 1:
        raise InputError(f"{archive_dir}: {ident!r} matches {len(matches)} runs: "
                         f"{', '.join(r.name for r in matches[:5])}")
    return matches[0]


def load_record(run: ArchivedRun) -> dict[str, Any]:
    try:
        record = json.loads(resolve_inside(run.path, RECORD_NAME).read_bytes())
    except (UnsafePath, ValueError) as exc:
        raise InputError(f"{run.name}: {RECORD_NAME} unreadable ({exc})") from None
    version = record.get("schema_version") if isinstance(record, dict) else None
    if not isinstance(version, int) or version > SCHEMA_VERSION:
        raise InputError(f"{run.name}: record schema version {version!r}; this arto-exec reads up to "
                         f"{SCHEMA_VERSION}")
    return record


def read_head(archive_dir: Path) -> tuple[dict[str, Any] | None, str | None]:
    """(head, None), (None, None) when there is no HEAD, or (None, what is wrong)."""
    path = Path(archive_dir) / HEAD_NAME
    if path.is_symlink():
        return None, "HEAD is a symbolic link"
    if not path.exists():
        return None, None
    try:
        return parse_head(path.read_bytes()), None
    except ValueError as exc:
        return None, f"HEAD unreadable: {exc}"


# ---- durable file-system steps ----------------------------------------------------------------------------------
@contextmanager
def archive_lock(archive: Path) -> Iterator[None]:
    with open(Path(archive) / LOCK_NAME, "a+") as fh:
        fcntl.flock(fh.fileno(), fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(fh.fileno(), fcntl.LOCK_UN)


def _in_use(path: Path) -> bool:
    with open(path, "rb") as fh:
        try:
            fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            return True
        fcntl.flock(fh.fileno(), fcntl.LOCK_UN)
    return False


def _copy(src: Path, dst: Path) -> None:
    dst.parent.mkdir(parents=True, exist_ok=True)
    with open(src, "rb") as fin, open(dst, "xb") as fout:
        shutil.copyfileobj(fin, fout, 1 << 20)


def _hash_and_sync(folder: Path) -> dict[str, dict[str, Any]]:
    """sha256 and size of every file of a staged run, each fsynced on the way."""
    files, odd = walk_files(folder)
    if odd:
        raise RuntimeError(f"a report writer left non-regular files in the run folder: {odd}")
    out = {}
    for rel in files:
        with open(folder / rel, "rb") as fh:
            data = fh.read()
            os.fsync(fh.fileno())
        out[rel] = {"sha256": sha256(data), "size": len(data)}
    return out


def _write_durably(path: Path, data: bytes) -> None:
    with open(path, "xb") as fh:
        fh.write(data)
        fh.flush()
        os.fsync(fh.fileno())


def _write_head(archive: Path, link: dict[str, Any]) -> None:
    tmp = archive / f".{HEAD_NAME}.tmp"
    with open(tmp, "wb") as fh:
        fh.write(canonical(link))
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, archive / HEAD_NAME)
    _fsync_dir(archive)


def _sync_dirs(folder: Path) -> None:
    for root, dirs, _ in os.walk(folder, topdown=False):
        _fsync_dir(Path(root))


def _fsync_dir(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY | os.O_DIRECTORY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def parse_utc(text: Any) -> datetime | None:
    try:
        t = datetime.fromisoformat(str(text))
    except ValueError:
        return None
    return t.astimezone(timezone.utc) if t.tzinfo else t.replace(tzinfo=timezone.utc)
