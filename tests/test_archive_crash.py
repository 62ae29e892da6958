"""A process killed (SIGKILL) at any point of archiving never leaves a run folder that verifies as complete.

The archiving runs in a forked child whose every durability step (``os.fsync``, ``os.rename``, ``os.replace``)
is counted; at the n-th one the child tells the parent and waits, and the parent kills it with SIGKILL. Every n
from the first to one past the last is tried. After each kill the archive must verify (the run is either absent
or complete), and ``compile_incomplete`` must then archive the run exactly once.
"""

from __future__ import annotations

import os
import shutil
import signal
import time
from pathlib import Path

import pytest
from test_report_support import make_run, plugins_with_validator

from arto_exec.report import compile_incomplete, compile_run, scan_runs, verify_archive
from arto_exec.report.archive import INCOMPLETE_DIR, STAGING_DIR

COUNTED = ("fsync", "rename", "replace")


def archive_in_child(archive: Path, work: Path, kill_at: int | None) -> int:
    """Run compile_run in a forked child; kill it with SIGKILL at durability step ``kill_at`` (None: let it
    finish). Returns how many durability steps the child had reached."""
    rfd, wfd = os.pipe()
    pid = os.fork()
    if pid == 0:  # child
        try:
            os.close(rfd)
            real = {name: getattr(os, name) for name in COUNTED}
            count = [0]

            def counted(name):
                def call(*args, **kwargs):
                    count[0] += 1
                    if count[0] == kill_at:
                        os.write(wfd, f"{count[0]}\n".encode())
                        time.sleep(60)  # the parent's SIGKILL lands here
                    return real[name](*args, **kwargs)
                return call

            for name in COUNTED:
                setattr(os, name, counted(name))
            compile_run(work, archive, plugins=plugins_with_validator())
            for name in COUNTED:
                setattr(os, name, real[name])
            os.write(wfd, f"done {count[0]}\n".encode())
        finally:
            os._exit(0)
    os.close(wfd)
    with os.fdopen(rfd) as pipe:
        line = pipe.readline().strip()
    os.kill(pid, signal.SIGKILL)
    _, status = os.waitpid(pid, 0)
    assert line, "the child died before reaching the kill point"
    if line.startswith("done"):
        return int(line.split()[1])
    assert os.WIFSIGNALED(status) and os.WTERMSIG(status) == signal.SIGKILL
    return int(line)


@pytest.fixture(scope="module")
def baseline(tmp_path_factory) -> Path:
    """An archive with one run in place and the working folder of a second run waiting to be archived."""
    root = tmp_path_factory.mktemp("crash")
    archive = root / "reports"
    plugins = plugins_with_validator()
    compile_run(make_run(archive / INCOMPLETE_DIR / "first", run_id="first", stop_after=2), archive, plugins=plugins)
    make_run(archive / INCOMPLETE_DIR / "second", run_id="second", stop_after=2)
    return archive


def test_kill_at_every_durability_step_never_leaves_a_bad_run(baseline, tmp_path):
    total = archive_in_child(_fresh(baseline, tmp_path / "count"), _work(tmp_path / "count"), None)
    assert total > 10  # every file, the MANIFEST, the folders, the rename, HEAD
    outcomes = set()
    for n in range(1, total + 1):
        archive = _fresh(baseline, tmp_path / f"k{n}")
        reached = archive_in_child(archive, _work(tmp_path / f"k{n}"), n)
        assert reached == n
        report = verify_archive(archive)
        assert report.ok, (n, report.problems)
        runs = scan_runs(archive)
        assert all(r.manifest is not None for r in runs)  # nothing half-made is visible as a run
        assert len(runs) in (1, 2)
        outcomes.add(len(runs))
        # recovery archives the run exactly once, whatever point the kill hit
        compile_incomplete(archive, plugins=plugins_with_validator())
        after = verify_archive(archive)
        assert after.ok and len(after.runs) == 2 and after.notes == [], (n, after.problems, after.notes)
        assert not [d for d in (archive / INCOMPLETE_DIR).iterdir() if d.is_dir()]
        assert sorted(c.run_id for c in after.runs) == ["first", "second"]
    assert outcomes == {1, 2}  # kills before and after the rename were both exercised
    assert not any((archive / STAGING_DIR).iterdir())


def _fresh(baseline: Path, root: Path) -> Path:
    shutil.copytree(baseline, root / "reports")
    return root / "reports"


def _work(root: Path) -> Path:
    return root / "reports" / INCOMPLETE_DIR / "second"
