"""Certification reports and the tamper-evident archive.

``compile_run(work_dir, archive_dir, plugins=..., signing_key=None)`` turns a run's working folder into an
archived run (record, every report writer's output, MANIFEST with the hash chain, optional Ed25519 signature);
``verify_archive`` checks it; ``revalidate_run`` re-runs the validators on it. See ``docs/reports.md``.
"""

from .archive import compile_incomplete, compile_run, find_run, load_record, scan_runs
from .record import build_record
from .record_schema import RECORD_SCHEMA, SCHEMA_VERSION, check_record
from .revalidate import revalidate_run
from .verify import verify_archive

__all__ = [
    "RECORD_SCHEMA", "SCHEMA_VERSION", "build_record", "check_record", "compile_incomplete", "compile_run",
    "find_run", "load_record", "revalidate_run", "scan_runs", "verify_archive",
]
