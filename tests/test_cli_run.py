"""``arto-exec run`` refuses bad options with exit 2 before any robot is created."""

from __future__ import annotations

import pytest
from repo_paths import REPO

from arto_exec.cli import main

GEAR = str(REPO / "procedures" / "a320_gear_and_flaps.yaml")


@pytest.fixture(autouse=True)
def no_robot(monkeypatch):
    """Any attempt to build a robot fails the test: input errors must be caught before."""
    import arto_exec.run_cli as run_cli

    def refuse(*a, **k):
        raise AssertionError("a robot was created for invalid input")

    monkeypatch.setattr(run_cli, "Sequencer", refuse, raising=False)


@pytest.mark.parametrize("args, message", [
    (["--fault", "nope=stuck"], "--fault:0:0: nope=stuck: no step 'nope' in a320_gear_and_flaps"),
    (["--fault", "ldg_up=stuck"], "--fault:0:0: ldg_up=stuck: a ldg has no fault 'stuck' (catalog: "),
    (["--fault", "ldg_up"], "--fault:0:0: ldg_up: expected STEP_ID=FAULT"),
    (["--robot", "abb://10.0.0.1"], "--robot:0:0: abb://10.0.0.1: unknown robot backend 'abb' (installed: sim, ur)"),
    (["--robot", "ur://192.0.2.1", "--fault", "ldg_up=weak_pull"],
     "--fault:0:0: ldg_up: fault injection is refused on a real robot"),
])
def test_bad_run_options_exit_2(args, message, capsys, tmp_path):
    rc = main(["run", GEAR, "--archive", str(tmp_path), *args])
    err = capsys.readouterr().err
    assert rc == 2
    assert err.startswith(message), err
    assert not any(tmp_path.iterdir())  # nothing archived, nothing started


def test_invalid_procedure_exits_2_without_running(capsys, tmp_path):
    rc = main(["run", str(REPO / "tests" / "badinput" / "p18_ldg_already_down.yaml"), "--archive", str(tmp_path)])
    assert rc == 2
    assert "LDG_LEVER is already at DOWN" in capsys.readouterr().err
