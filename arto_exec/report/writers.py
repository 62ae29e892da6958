"""The built-in report writers (JSON record, HTML, JUnit XML, ATML), offered through the ``arto_report_writers`` hook.

A writer has ``name`` (what ``reports export --format`` names), ``suffix`` and ``write(record, run_dir) -> Path``,
writing one file into the run folder. A third-party writer is a plugin returning such objects.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

from ..plugins import hookimpl
from .record import RECORD_NAME, record_bytes


@dataclass(frozen=True)
class FileWriter:
    name: str
    suffix: str
    filename: str
    render: Callable[[dict[str, Any], Path], bytes]
    media_type: str = "application/octet-stream"

    def write(self, record: dict[str, Any], run_dir: Path) -> Path:
        path = Path(run_dir) / self.filename
        path.write_bytes(self.render(record, Path(run_dir)))
        return path


def _json(record: dict[str, Any], run_dir: Path) -> bytes:
    return record_bytes(record)


def _html(record: dict[str, Any], run_dir: Path) -> bytes:
    from .html_report import render_html

    return render_html(record, run_dir)


def _junit(record: dict[str, Any], run_dir: Path) -> bytes:
    from .junit_report import render_junit

    return render_junit(record)


def _atml(record: dict[str, Any], run_dir: Path) -> bytes:
    from .atml_report import render_atml

    return render_atml(record)


WRITERS = (
    FileWriter("json", ".json", RECORD_NAME, _json, "application/json"),
    FileWriter("html", ".html", "report.html", _html, "text/html"),
    FileWriter("junit", ".xml", "junit.xml", _junit, "application/xml"),
    FileWriter("atml", ".xml", "atml.xml", _atml, "application/xml"),
)


@hookimpl
def arto_report_writers() -> list[FileWriter]:
    return list(WRITERS)
