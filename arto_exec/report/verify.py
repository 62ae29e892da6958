"""``reports verify``: every file, every hash, the chain and the signatures of an archive (or of one run in it).

Each problem is one line naming the run and what is wrong with it: a changed, missing or added file, an unreadable
or forged MANIFEST, a signature that does not verify, a run missing from the chain, runs out of order, a HEAD that
does not name the last run. Notes are facts a reader should know that are not tampering (an incomplete run, a
writer that failed when the run was archived, HEAD one run behind after an interrupted archiving).
"""

from __future__ import annotations

import base64
import binascii
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable

from ..recording import sha256_file
from . import signing
from .archive import ArchivedRun, find_run, read_head, scan_runs
from .manifest import CONTROL_FILES, HEAD_NAME, SIGNATURE_NAME, sha256
from .record import RECORD_NAME
from .safepath import UnsafePath, check_relative, resolve_inside, walk_files


@dataclass
class RunCheck:
    name: str
    sequence: int | None = None
    run_id: str | None = None
    signed_by: str | None = None  # key id of a valid signature
    complete: bool | None = None  # the record's own flag (None: record unreadable)
    outcome: str | None = None
    problems: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)


@dataclass
class VerifyReport:
    runs: list[RunCheck]
    problems: list[str]
    notes: list[str]
    head: dict[str, Any] | None

    @property
    def ok(self) -> bool:
        return not self.problems


def verify_archive(archive_dir: Path, run: str | None = None, *, trusted_keys: Iterable[bytes] = ()) -> VerifyReport:
    """Check the whole archive, or with ``run`` (any ID ``find_run`` accepts) that run and its links in the chain."""
    archive = Path(archive_dir)
    runs = scan_runs(archive)
    trusted = {signing.key_id(k) for k in trusted_keys}
    selected = {find_run(archive, run).name} if run is not None else {r.name for r in runs}
    checks = {r.name: check_run(r, trusted) for r in runs if r.name in selected}
    problems: list[str] = []
    notes: list[str] = []
    for c in checks.values():
        problems += [f"{c.name}: {p}" for p in c.problems]
        notes += [f"{c.name}: {n}" for n in c.notes]
    head, head_error = read_head(archive)
    for text, involved in _chain_problems(runs, head, head_error):
        if run is None or involved & selected:
            problems.append(text)
    for text, involved in _chain_notes(runs, head) if head_error is None else ():
        if run is None or involved & selected:
            notes.append(text)
    if run is None:
        problems += _stray_entries(archive)
    return VerifyReport(list(checks.values()), problems, notes, head)


def check_run(run: ArchivedRun, trusted: set[str]) -> RunCheck:
    c = RunCheck(run.name)
    if run.manifest is None:
        c.problems.append(run.error or "MANIFEST unreadable")
        return c
    m = run.manifest
    c.sequence, c.run_id = m["sequence"], m["run_id"]
    if m["run"] != run.name:
        c.problems.append(f"folder is named {run.name!r} but its MANIFEST says {m['run']!r} (renamed or swapped)")
    _check_files(run, m, c)
    _check_signature(run, m, trusted, c)
    _check_record(run, m, c)
    for wname, err in sorted(m.get("writer_errors", {}).items()):
        c.notes.append(f"report writer {wname} failed when the run was archived: {err}")
    return c


def _check_files(run: ArchivedRun, m: dict[str, Any], c: RunCheck) -> None:
    on_disk, odd = walk_files(run.path)
    c.problems += [f"{name} is a symbolic link or special file" for name in odd]
    present = set(on_disk) - set(CONTROL_FILES)
    for name, entry in sorted(m["files"].items()):
        try:
            check_relative(name)
        except UnsafePath as exc:
            c.problems.append(f"MANIFEST lists an unsafe file name: {exc}")
            continue
        if name not in present:
            c.problems.append(f"file missing: {name}")
            continue
        path = run.path / name
        if path.stat().st_size != entry["size"] or sha256_file(path) != entry["sha256"]:
            c.problems.append(f"file changed: {name} (sha256 differs from the MANIFEST)")
    for name in sorted(present - set(m["files"])):
        c.problems.append(f"file not in the MANIFEST (added): {name}")


def _check_signature(run: ArchivedRun, m: dict[str, Any], trusted: set[str], c: RunCheck) -> None:
    sig_path = run.path / SIGNATURE_NAME
    declared = m.get("signature")
    if declared is None:
        if sig_path.exists():
            c.problems.append(f"{SIGNATURE_NAME} present but the MANIFEST declares no signature")
        if trusted:
            c.problems.append("not signed, but trusted keys were given")
        return
    try:
        public = base64.b64decode(declared["public_key"], validate=True)
    except (binascii.Error, ValueError):
        c.problems.append("MANIFEST names an unreadable public key")
        return
    kid = signing.key_id(public)
    if declared.get("key_id") != kid:
        c.problems.append(f"MANIFEST key id {declared.get('key_id')!r} does not match its public key ({kid})")
    if not sig_path.is_file() or sig_path.is_symlink():
        c.problems.append(f"{SIGNATURE_NAME} missing, though the MANIFEST declares a signature by key {kid}")
        return
    err = signing.check_signature(public, sig_path.read_bytes(), run.manifest_bytes or b"")
    if err:
        c.problems.append(f"{SIGNATURE_NAME}: {err}")
        return
    if trusted and kid not in trusted:
        c.problems.append(f"signed by key {kid}, which is not one of the trusted keys")
        return
    c.signed_by = kid


def _check_record(run: ArchivedRun, m: dict[str, Any], c: RunCheck) -> None:
    if RECORD_NAME not in m["files"]:
        c.problems.append(f"the MANIFEST lists no {RECORD_NAME}")
        return
    try:
        record = json.loads(resolve_inside(run.path, RECORD_NAME).read_bytes())
    except (UnsafePath, ValueError) as exc:
        c.problems.append(f"{RECORD_NAME} unreadable: {exc}")
        return
    if not isinstance(record, dict):
        c.problems.append(f"{RECORD_NAME} is not a record")
        return
    if record.get("run_id") != m["run_id"]:
        c.problems.append(f"{RECORD_NAME} is of run {record.get('run_id')!r}, the MANIFEST of run {m['run_id']!r}")
    c.complete, c.outcome = bool(record.get("complete")), record.get("outcome")
    if not c.complete:
        c.notes.append(f"incomplete run: {record.get('incomplete_reason') or 'the run log never finished'}")


def _chain_problems(runs: list[ArchivedRun], head: dict | None, head_error: str | None):
    """(problem, names of the runs involved) for the links between runs and for HEAD."""
    linked = sorted((r for r in runs if r.manifest is not None), key=lambda r: (r.manifest["sequence"], r.name))
    by_seq: dict[int, ArchivedRun] = {}
    for r in linked:
        seq = r.manifest["sequence"]
        if seq in by_seq:
            yield (f"{r.name}: claims sequence {seq}, as does {by_seq[seq].name}", {r.name, by_seq[seq].name})
        else:
            by_seq[seq] = r
    top = max(by_seq, default=0)
    if head is not None:
        top = max(top, head["sequence"])
    for seq in range(1, top + 1):
        r = by_seq.get(seq)
        nxt = by_seq.get(seq + 1)
        if r is None:
            named = (nxt.manifest.get("previous") or {}).get("run") if nxt else (
                head["run"] if head and head["sequence"] == seq else None)
            who = f"run {named!r} (sequence {seq})" if named else f"the run with sequence {seq}"
            by = f"; {nxt.name} chains to it" if nxt else "; HEAD names it" if named else ""
            yield (f"chain: {who} is missing from the archive (deleted?){by}", {nxt.name} if nxt else set())
            continue
        prev_link = r.manifest.get("previous")
        if seq == 1:
            if prev_link is not None:
                yield (f"{r.name}: sequence 1 but chained to {prev_link['run']!r}", {r.name})
            continue
        before = by_seq.get(seq - 1)
        if before is None:
            continue  # reported as missing above
        if prev_link is None:
            yield (f"{r.name}: sequence {seq} but not chained to any earlier run", {r.name})
        elif prev_link["manifest_sha256"] != sha256(before.manifest_bytes or b""):
            yield (f"chain broken between {before.name} (sequence {seq - 1}) and {r.name} (sequence {seq}): "
                   f"{before.name}'s MANIFEST is not the one {r.name} was chained to (rewritten or replaced)",
                   {r.name, before.name})
        elif prev_link["run"] != before.name or prev_link["sequence"] != seq - 1:
            yield (f"{r.name}: chained to {prev_link['run']!r}, but sequence {seq - 1} is {before.name} "
                   "(runs renamed or reordered)", {r.name, before.name})
    yield from _head_problems(by_seq, head, head_error)


def _head_problems(by_seq: dict[int, ArchivedRun], head: dict | None, head_error: str | None):
    last = by_seq[max(by_seq)] if by_seq else None
    involved = {last.name} if last else set()
    if head_error:
        yield (f"archive {head_error}", involved)
        return
    if head is None:
        if last is not None and not _head_lags_by_one(by_seq, None):
            yield (f"archive {HEAD_NAME} missing, though the archive holds runs", involved)
        return
    if last is None or head["sequence"] > last.manifest["sequence"]:
        return  # the missing newest run(s) are reported by the sequence check
    if head["sequence"] == last.manifest["sequence"]:
        if head["manifest_sha256"] != sha256(last.manifest_bytes or b"") or head["run"] != last.name:
            yield (f"archive {HEAD_NAME} does not match the last run {last.name} ({HEAD_NAME} or its MANIFEST "
                   "changed)", involved)
        return
    if not _head_lags_by_one(by_seq, head):
        yield (f"archive {HEAD_NAME} names sequence {head['sequence']} ({head['run']}), but the chain goes on to "
               f"{last.name} (sequence {last.manifest['sequence']}) ({HEAD_NAME} rolled back?)", involved)


def _head_lags_by_one(by_seq: dict[int, ArchivedRun], head: dict | None) -> bool:
    """The newest run is in place but HEAD still names its predecessor (no HEAD: the first run)."""
    last = by_seq[max(by_seq)]
    link = last.manifest.get("previous")
    if head is None:
        return last.manifest["sequence"] == 1 and link is None
    return (last.manifest["sequence"] == head["sequence"] + 1 and link is not None
            and link["manifest_sha256"] == head["manifest_sha256"])


def _chain_notes(runs: list[ArchivedRun], head: dict | None):
    by_seq = {r.manifest["sequence"]: r for r in runs if r.manifest is not None}
    if by_seq and (head is None or head["sequence"] < max(by_seq)) and _head_lags_by_one(by_seq, head):
        last = by_seq[max(by_seq)]
        yield (f"archive {HEAD_NAME} is one run behind {last.name} (archiving was interrupted after the run was "
               "in place); the next archived run brings it up to date", {last.name})


def _stray_entries(archive: Path) -> list[str]:
    out = []
    for entry in sorted(archive.iterdir()):
        if entry.name.startswith(".") or entry.name == HEAD_NAME:
            continue
        if entry.is_symlink():
            out.append(f"{entry.name}: a symbolic link in the archive (not a run folder)")
        elif not entry.is_dir():
            out.append(f"{entry.name}: a file in the archive that belongs to no run (added?)")
    return out
