"""Shared fixtures. Tests run from any directory; paths are anchored at the repository root."""

from __future__ import annotations

import os
from pathlib import Path

import pytest



@pytest.fixture(scope="session")
def plugins():
    """The installed plugins (read-only: a test that registers a plugin makes its own ``Plugins()``)."""
    from arto_exec.plugins import Plugins

    return Plugins()


@pytest.fixture
def real_data() -> Path:
    """The folder of real ARTO recordings (ARTO_REAL_DATA); tests using it skip when it is not set."""
    env = os.environ.get("ARTO_REAL_DATA")
    if not env or not Path(env).is_dir():
        pytest.skip("ARTO_REAL_DATA is not set to the folder of real ARTO recordings (see ../shared/data/arto_real)")
    return Path(env)
