"""``reports export``: one report of an archived run, only after the run verifies.

The writer's archived output is returned as it was archived; a format whose writer was not installed when the run
was archived (or failed then) is rendered now from the archived record, in a scratch copy of the run folder.
"""

from __future__ import annotations

import shutil
import tempfile
from pathlib import Path
from typing import Any

from ..errors import InputError
from .archive import find_run, load_record
from .safepath import resolve_inside
from .verify import verify_archive


def export_report(archive_dir: Path, ident: str, fmt: str, *, plugins: Any = None) -> bytes:
    run = find_run(archive_dir, ident)
    check = verify_archive(archive_dir, run.name)
    if not check.ok:
        raise InputError(f"{run.name} does not verify, not exported: {check.problems[0]}")
    assert run.manifest is not None  # a run that verifies has one
    name = run.manifest["reports"].get(fmt)
    if name is not None:
        return resolve_inside(run.path, name).read_bytes()
    if plugins is None:
        from ..plugins import get_plugins

        plugins = get_plugins()
    writer = next((w for w in plugins.report_writers() if getattr(w, "name", None) == fmt), None)
    if writer is None:
        raise InputError(f"no report writer {fmt!r} is installed")
    record = load_record(run)
    with tempfile.TemporaryDirectory(prefix="arto-export-") as tmp:
        scratch = Path(tmp) / "run"
        shutil.copytree(run.path, scratch)
        return Path(writer.write(record, scratch)).read_bytes()
