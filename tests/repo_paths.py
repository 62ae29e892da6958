"""Paths every test may need, anchored at the repository root (importable as ``repo_paths`` from tests)."""

from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
COCKPIT = REPO / "procedures" / "cockpits" / "a320_single_seat.yaml"
PROCEDURES = sorted((REPO / "procedures").glob("*.yaml"))
