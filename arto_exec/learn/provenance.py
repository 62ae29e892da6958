"""Where training data came from: the sha256 of the simulator sources, and the provenance file of a data folder.

A shipped model is only as good as the simulator that made its data. ``simulator_sources()`` hashes the files that
decide what ``arto-exec simulate`` writes (the simulator and the component plugins' mechanisms and programs);
``arto_exec.learn.reproduce`` stores it in ``<data>/provenance.json`` when it simulates, ``arto-exec train`` copies
that file into the model's ``training_data``, and ``reproduce --check`` says which models are stale.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any

from ..recording import sha256_file

REPO = Path(__file__).resolve().parents[2]
SIMULATOR_SOURCES = ("arto_exec/robot/sim/*.py", "plugins/components/*.py")
PROVENANCE = "provenance.json"


def simulator_sources(repo: Path = REPO) -> dict[str, Any]:
    """``{"sha256": one hash over all files, "files": {relative path: sha256}}`` (files sorted by path)."""
    files = {str(p.relative_to(repo)): sha256_file(p)
             for pattern in SIMULATOR_SOURCES for p in sorted(Path(repo).glob(pattern)) if p.is_file()}
    files = dict(sorted(files.items()))
    combined = hashlib.sha256("".join(f"{k}\0{v}\n" for k, v in files.items()).encode()).hexdigest()
    return {"sha256": combined if files else None, "files": files}


def read_provenance(data_dir: Path) -> dict[str, Any] | None:
    """The folder's ``provenance.json``, or None when it has none (data not made by ``reproduce``)."""
    path = Path(data_dir) / PROVENANCE
    if not path.is_file():
        return None
    return json.loads(path.read_text())


def write_provenance(data_dir: Path, info: dict[str, Any]) -> Path:
    path = Path(data_dir) / PROVENANCE
    path.write_text(json.dumps(info, indent=2, sort_keys=True) + "\n")
    return path


def changed_files(recorded: dict[str, Any], current: dict[str, Any]) -> list[str]:
    """Source files added, removed or changed between two ``simulator_sources()`` results."""
    a, b = recorded.get("files", {}), current.get("files", {})
    return sorted(k for k in set(a) | set(b) if a.get(k) != b.get(k))
