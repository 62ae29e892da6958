"""``arto-exec reports list|show|verify|export|revalidate|recover|keygen|schema``.

Every subcommand takes ``--archive DIR`` (default ``reports/``). Exit codes: 0 fine, 1 the archive does not verify
or a verdict differs, 2 bad input (no such archive or run, bad date, bad key).
"""

from __future__ import annotations

import argparse
import json
import sys
from datetime import datetime
from pathlib import Path
from ..errors import InputError
from ..runinfo import EXIT_FAIL, EXIT_OK
from .archive import parse_utc

DEFAULT_ARCHIVE = "reports"
FORMATS = ("html", "junit", "atml", "json")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("reports", help="list, show, verify, export and revalidate archived runs")
    rsub = p.add_subparsers(dest="reports_command", metavar="SUBCOMMAND")
    rsub.required = True

    def add(name: str, help: str, func) -> argparse.ArgumentParser:
        q = rsub.add_parser(name, help=help)
        q.add_argument("--archive", default=DEFAULT_ARCHIVE, help="report archive folder (default reports/)")
        q.set_defaults(func=func)
        return q

    q = add("list", "archived runs in the order they were archived (newest last)", cmd_list)
    q.add_argument("--procedure", help="only runs of this procedure id")
    q.add_argument("--outcome", type=str.upper, choices=["PASS", "FAIL", "INCONCLUSIVE", "ERROR", "INCOMPLETE"],
                   help="only runs with this overall outcome")
    q.add_argument("--since", help="only runs started at or after this date (YYYY-MM-DD or ISO 8601, UTC if no zone)")
    q.add_argument("--json", action="store_true")

    q = add("show", "one run: summary and step verdicts", cmd_show)
    q.add_argument("id", help="run folder name, run id, or a unique prefix")
    q.add_argument("--json", action="store_true", help="print the record")

    q = add("verify", "check every file, hash, chain link and signature (of the archive, or of one run)", cmd_verify)
    q.add_argument("id", nargs="?", help="only this run (and its links in the chain)")
    q.add_argument("--trusted-key", action="append", default=[], metavar="PUBKEY",
                   help="station public key (PEM) every run must be signed with; repeatable")

    q = add("export", "write one of a run's reports (checked against its MANIFEST first)", cmd_export)
    q.add_argument("id")
    q.add_argument("--format", required=True, choices=FORMATS)
    q.add_argument("--out", help="file to write (default: standard output)")

    q = add("revalidate", "re-run the validators on a run's recordings and confirm the same verdicts", cmd_revalidate)
    q.add_argument("id")
    q.add_argument("--models", help="folder of validator models (default: the shipped models/)")

    add("recover", "archive the working folders that crashed runs left in .incomplete/ (marked incomplete)",
        cmd_recover).add_argument("--sign-key", help="Ed25519 private key (PEM) to sign the manifests")

    q = add("keygen", "create an Ed25519 station key pair for signing manifests", cmd_keygen)
    q.add_argument("out", help="private key file to create (the public key goes to OUT.pub)")

    add("schema", "print the JSON Schema of record.json", cmd_schema)


# ---- handlers ---------------------------------------------------------------------------------------------------
def cmd_list(args: argparse.Namespace) -> int:
    from .archive import load_record, scan_runs

    since = _parse_since(args.since) if args.since else None
    rows = []
    runs = sorted(scan_runs(Path(args.archive)),
                  key=lambda r: (r.manifest is None, (r.manifest or {}).get("sequence", 0)))
    for run in runs:
        if run.manifest is None:
            rows.append({"run": run.name, "error": run.error})
            continue
        try:
            rec = load_record(run)
        except InputError as exc:
            rows.append({"run": run.name, "error": str(exc)})
            continue
        if args.procedure and rec["procedure"].get("id") != args.procedure:
            continue
        if args.outcome and rec.get("outcome") != args.outcome:
            continue
        started = parse_utc(rec.get("started"))
        if since and (started is None or started < since):
            continue
        rows.append({"run": run.name, "run_id": rec.get("run_id"), "procedure": rec["procedure"].get("id"),
                     "started": rec.get("started"), "outcome": rec.get("outcome"), "summary": rec.get("summary"),
                     "backend": rec.get("station", {}).get("backend"), "sequence": run.manifest["sequence"],
                     "signed": run.manifest.get("signature") is not None})
    if args.json:
        print(json.dumps(rows, indent=2))
        return EXIT_OK
    # plain lines, one per run: readable at any terminal width and easy to grep
    for r in rows:
        if "error" in r:
            print(f"    ? {r['run']}  {r['error']}")
            continue
        s = r["summary"] or {}
        counts = " ".join(f"{o[0]}{s.get(o, 0)}" for o in ("PASS", "FAIL", "INCONCLUSIVE", "ERROR", "SKIPPED"))
        print(f"{r['sequence']:5d} {r['run']}  {r['outcome']:<12} {counts}  {r['backend']}"
              f"{'  signed' if r['signed'] else ''}")
    print(f"{len(rows)} run(s) in {args.archive}")
    return EXIT_OK


def cmd_show(args: argparse.Namespace) -> int:
    from .archive import find_run, load_record

    run = find_run(Path(args.archive), args.id)
    rec = load_record(run)
    if args.json:
        print(json.dumps(rec, indent=2, sort_keys=True, ensure_ascii=False))
        return EXIT_OK
    proc = rec["procedure"]
    print(f"{run.name}  {proc.get('id')}: {proc.get('title')}")
    print(f"outcome {rec['outcome']} ({'complete' if rec['complete'] else 'INCOMPLETE'}), started "
          f"{rec.get('started')}, operator {rec.get('operator') or '-'}, "
          f"backend {rec.get('station', {}).get('backend')}")
    if rec.get("abort_reason"):
        print(f"aborted: {rec['abort_reason']}")
    width = max((len(s["id"]) for s in rec["steps"]), default=4)
    for s in rec["steps"]:
        cls = "" if s.get("class_index") is None else f"class {s['class_index']} {s.get('class_label') or ''}".strip()
        conf = "" if s.get("confidence") is None else f"{100 * s['confidence']:.1f} %"
        facts = "  ".join(x for x in (s.get("requirement") or "", cls, conf, s.get("cause") or "") if x)
        print(f"  {s['id']:<{width}}  {s['outcome']:<12}  {facts}")
    for p in rec.get("problems", []):
        print(f"note: {p}")
    return EXIT_OK


def cmd_verify(args: argparse.Namespace) -> int:
    from .signing import load_public_key
    from .verify import verify_archive

    keys = [load_public_key(Path(k)) for k in args.trusted_key]
    report = verify_archive(Path(args.archive), args.id, trusted_keys=keys)
    for n in report.notes:
        print(f"note: {n}")
    for p in report.problems:
        print(f"PROBLEM: {p}")
    signed = sum(c.signed_by is not None for c in report.runs)
    head = report.head["manifest_sha256"] if report.head else "none"
    if report.ok:
        print(f"OK: {len(report.runs)} run(s) verified ({signed} signed), chain intact; head {head}")
        return EXIT_OK
    print(f"FAILED: {len(report.problems)} problem(s) in {args.archive}", file=sys.stderr)
    return EXIT_FAIL


def cmd_export(args: argparse.Namespace) -> int:
    from .export import export_report

    data = export_report(Path(args.archive), args.id, args.format)
    if args.out:
        Path(args.out).write_bytes(data)
    else:
        sys.stdout.buffer.write(data)
        sys.stdout.flush()
    return EXIT_OK


def cmd_revalidate(args: argparse.Namespace) -> int:
    from ..plugins import get_plugins
    from .revalidate import revalidate_run

    report = revalidate_run(Path(args.archive), args.id, plugins=get_plugins(),
                            model_dir=Path(args.models) if args.models else None)
    for c in report.checks:
        tag = "same" if c.same else "DIFFERENT"
        print(f"{c.step_id} (attempt {c.attempt}): {tag}" + ("" if c.same else f": {'; '.join(c.differences)}"))
    for n in report.notes:
        print(f"note: {n}")
    for p in report.problems:
        print(f"PROBLEM: {p}")
    same = sum(c.same for c in report.checks)
    print(f"{'OK' if report.ok else 'FAILED'}: {same} of {len(report.checks)} verdict(s) identical in {report.run}")
    return EXIT_OK if report.ok else EXIT_FAIL


def cmd_recover(args: argparse.Namespace) -> int:
    from ..plugins import get_plugins
    from .archive import compile_incomplete

    done = compile_incomplete(Path(args.archive), plugins=get_plugins(),
                              signing_key=Path(args.sign_key) if args.sign_key else None)
    for path in done:
        print(f"archived: {path}")
    print(f"{len(done)} run(s) recovered")
    return EXIT_OK


def cmd_keygen(args: argparse.Namespace) -> int:
    from .signing import generate_key, key_id, load_public_key

    private, public = generate_key(Path(args.out))
    print(f"private key: {private} (keep it on the station, mode 0600)\npublic key: {public} "
          f"(key id {key_id(load_public_key(public))}; give it to whoever verifies)")
    return EXIT_OK


def cmd_schema(args: argparse.Namespace) -> int:
    from .record_schema import RECORD_SCHEMA

    print(json.dumps(RECORD_SCHEMA, indent=2))
    return EXIT_OK


# ---- helpers ----------------------------------------------------------------------------------------------------
def _parse_since(text: str) -> datetime:
    t = parse_utc(text)
    if t is None:
        raise InputError(f"--since: {text!r} is not a date (YYYY-MM-DD or ISO 8601)")
    return t
