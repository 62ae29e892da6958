"""The preflight plans every step before anything moves; `arto-exec plan` reports per step figures."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml

from arto_exec.cli import main
from arto_exec.errors import InputError
from arto_exec.planning import Planner
from arto_exec.procedure.load import load_procedure
from test_planning_support import plannable_cockpit_dir

FIGURE_KEYS = {"id", "path_length_rad", "duration_s", "min_clearance_m", "planning_time_ms"}


@pytest.fixture(scope="module")
def root(tmp_path_factory) -> Path:
    return plannable_cockpit_dir(tmp_path_factory.mktemp("procedures"))


def _with_extra_components(root: Path, tmp: Path, extra: list[dict], panels: list[dict] = ()) -> Path:
    data = yaml.safe_load((root / "cockpits" / "a320_single_seat.yaml").read_text())
    data["components"] += extra
    data["panels"] += list(panels)
    (tmp / "cockpits").mkdir(exist_ok=True)
    (tmp / "cockpits" / "cockpit.yaml").write_text(yaml.safe_dump(data, sort_keys=False))
    return tmp / "cockpits" / "cockpit.yaml"


def _button(cid: str, position: list[float]) -> dict:
    return {"id": cid, "type": "button", "position": position, "normal": [0, -1, 0], "x_axis": [-1, 0, 0],
            "body": {"size": [0.022, 0.022, 0.006], "offset": [0, 0, -0.003]}, "max_force_n": 25,
            "params": {"travel_m": 0.004, "snap_at_m": 0.0025, "actuation_force_n": 6.0, "snap_drop": 0.35,
                       "latching": True, "command_force_n": 10}, "state": "off"}


def _procedure(tmp: Path, steps: list[dict]) -> Path:
    path = tmp / "proc.yaml"
    path.write_text(yaml.safe_dump({"schema_version": 1, "id": "reach", "title": "reachability",
                                    "cockpit": "cockpits/cockpit.yaml", "steps": steps}, sort_keys=False))
    return path


@pytest.fixture
def unreachable_procedure(root, tmp_path) -> Path:
    far = _button("FAR_BUTTON", [-0.84, 0.74, 0.74])  # a corner of the workspace envelope, 1.3 m from the shoulder
    covered = _button("COVERED_BUTTON", [0.30, 0.694, 0.20])
    cover = {"id": "cover", "center": [0.30, 0.62, 0.20], "size": [0.12, 0.02, 0.12]}  # a plate in front of it
    _with_extra_components(root, tmp_path, [far, covered], [cover])
    return _procedure(tmp_path, [
        {"id": "first_ok", "action": "press", "component": "AUTOBRAKE_LO"},
        {"id": "press_far", "action": "press", "component": "FAR_BUTTON"},
        {"id": "middle_ok", "action": "press", "component": "AUTOBRAKE_MED"},
        {"id": "press_covered", "action": "press", "component": "COVERED_BUTTON"},
    ])


def test_preflight_reports_every_unplannable_step(unreachable_procedure, plugins):
    proc = load_procedure(unreachable_procedure, plugins.component_types)
    with pytest.raises(InputError) as exc:
        Planner(proc.cockpit).preflight(proc, plugins.component_types)
    lines = [str(p) for p in exc.value.problems]
    assert len(lines) == 2, lines
    assert lines[0].endswith("steps[1].component: step press_far: unreachable: no IK solution for the standoff "
                             "pose of FAR_BUTTON")
    assert "proc.yaml:" in lines[0]
    assert "steps[3].component: step press_covered: collision with cover" in lines[1]
    assert exc.value.problems[0].line > 0


def test_check_and_run_stop_before_anything_moves(unreachable_procedure, tmp_path, capsys):
    assert main(["check", str(unreachable_procedure)]) == 2
    err = capsys.readouterr().err
    assert "step press_far: unreachable: no IK solution for the standoff pose of FAR_BUTTON" in err
    assert "step press_covered: collision with cover" in err
    archive = tmp_path / "archive"
    assert main(["run", str(unreachable_procedure), "--archive", str(archive), "--quiet"]) == 2
    recordings = list(archive.rglob("*.npz")) if archive.exists() else []
    assert recordings == []  # nothing was recorded: the robot never moved


def test_every_demo_procedure_plans(root, plugins):
    for path in sorted(root.glob("*.yaml")):
        proc = load_procedure(path, plugins.component_types)
        figures = Planner(proc.cockpit, speed_factor=proc.speed_factor).preflight(proc, plugins.component_types)
        assert list(figures) == [s.id for s in proc.steps]
        for fig in figures.values():
            assert fig["path_length_rad"] > 0 and fig["duration_s"] > 0
            assert fig["min_clearance_m"] > 0.0 and fig["planning_time_ms"] > 0
        assert "return_home" in figures[proc.steps[-1].id]


def test_plan_cli_prints_one_json_object_per_step(root, capsys):
    path = root / "a320_gear_and_flaps.yaml"
    assert main(["plan", str(path), "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert [r["id"] for r in rows][:3] == ["ldg_up", "ldg_down", "flap_1"]
    assert all(set(r) == FIGURE_KEYS for r in rows)
    assert all(r["min_clearance_m"] >= 0.01 for r in rows)  # levers are grasped: nothing nearer than the margin
    assert main(["plan", str(path)]) == 0
    assert "ldg_up" in capsys.readouterr().out


def test_plan_cli_reports_unreachable_steps_as_input_errors(unreachable_procedure, capsys):
    assert main(["plan", str(unreachable_procedure), "--json"]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    assert "press_far: unreachable" in captured.err
