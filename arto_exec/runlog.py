"""The run log: one JSON object per line, flushed and fsynced as the run goes, so a crash leaves a usable record.

A run's working folder (``<archive>/.incomplete/<run_id>/``) holds ``runlog.jsonl``, ``recordings/`` and
``evidence/``; the report compiler (``arto_exec.report``) turns it into the archived run.

Events (every line has ``event``, ``seq`` and ``time``, an ISO 8601 UTC timestamp):

- ``run_started``: ``run_id``, ``procedure`` (id, title, file, sha256, requirements, steps), ``cockpit`` (id, title,
  file, sha256), ``station`` (backend, robot info, software version, git commit, host), ``operator``, ``seed``,
  ``faults`` (step id -> fault name, simulator only), ``options``
- ``preflight``: ``steps`` (step id -> planning figures)
- ``model_used``: ``component_type``, ``model`` (type, version, sha256, metrics, ...)
- ``step_started``: ``step_id``, ``attempt``
- ``recording_saved``: ``step_id``, ``attempt``, ``file`` (relative to the run folder), ``sha256``, ``samples``
- ``step_finished``: ``step_id``, ``result`` (``StepResult.to_dict()``)
- ``run_finished``: ``exit_code``, ``summary`` (outcome -> count), ``aborted``, ``reason``
"""

from __future__ import annotations

import fcntl
import json
import os
from datetime import datetime, timezone
from pathlib import Path
from typing import Any, Iterator

RUNLOG_NAME = "runlog.jsonl"


def utc_now() -> str:
    return datetime.now(timezone.utc).isoformat(timespec="milliseconds").replace("+00:00", "Z")


class RunLog:
    def __init__(self, path: Path) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._fh = open(self.path, "a", encoding="utf-8")
        # Held for the life of the run: ``reports recover`` skips a run whose log is still locked (alive).
        fcntl.flock(self._fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        self._seq = 0

    def write(self, event: str, **fields: Any) -> dict[str, Any]:
        self._seq += 1
        entry = {"event": event, "seq": self._seq, "time": utc_now(), **fields}
        self._fh.write(json.dumps(entry, sort_keys=True, default=_default) + "\n")
        self._fh.flush()
        os.fsync(self._fh.fileno())
        return entry

    def close(self) -> None:
        if not self._fh.closed:
            self._fh.close()

    def __enter__(self) -> "RunLog":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()


def read_runlog(path: Path) -> Iterator[dict[str, Any]]:
    """Events of a run log; a torn last line (the process died mid-write) is skipped."""
    with open(path, encoding="utf-8") as fh:
        for line in fh:
            line = line.strip()
            if not line:
                continue
            try:
                yield json.loads(line)
            except json.JSONDecodeError:
                return


def _default(obj: Any) -> Any:
    import numpy as np

    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, Path):
        return str(obj)
    if hasattr(obj, "value"):  # enums
        return obj.value
    raise TypeError(f"not JSON serialisable: {type(obj).__name__}")
