"""The product as a test engineer uses it: ``arto-exec run`` of the demo procedures on the simulator.

Nominal runs pass every step; injected physical faults make exactly those steps FAIL (or INCONCLUSIVE, never
PASS) with the expected cause while the rest pass; a protective stop mid-procedure gives ERROR, SKIPPED for the
rest, exit code 3 and a complete, verifiable report.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from repo_paths import REPO

from arto_exec.cli import main
from arto_exec.report import verify_archive

PROCS = {p.stem: p for p in sorted((REPO / "procedures").glob("*.yaml"))}
MODELS = REPO / "models"
TYPES = ("button", "switch", "knob", "flap", "ldg", "speedbrake")

needs_models = pytest.mark.skipif(
    not all((MODELS / t / "metadata.json").exists() for t in TYPES),
    reason="the shipped validator models are missing from models/ (see docs/validators.md to reproduce them)",
)


def run(procedure: str, archive: Path, *extra: str) -> tuple[int, dict]:
    rc = main(["run", str(PROCS[procedure]), "--archive", str(archive), "--quiet", "--seed", "3", *extra])
    runs = sorted(p for p in archive.iterdir() if p.is_dir() and not p.name.startswith("."))
    assert runs, "no archived run"
    record = json.loads((runs[-1] / "record.json").read_text())
    return rc, record


def outcomes(record: dict) -> dict[str, str]:
    return {s["id"]: s["outcome"] for s in record["steps"]}


def wrong_passes(archive: Path, record: dict) -> list[tuple[str, int, int]]:
    """PASS steps whose recording the simulated mechanism says did something else than commanded: the false
    passes by the simulator's own ground truth (a validator agreeing with itself proves nothing)."""
    from arto_exec.recording import Recording

    run_dir = next(p for p in sorted(archive.iterdir()) if p.is_dir() and not p.name.startswith("."))
    out = []
    for s in record["steps"]:
        if s["outcome"] == "PASS":
            truth = Recording.load(run_dir / s["recording"]["file"]).meta["ground_truth"]["label"]
            if truth != s["expected_class"]:
                out.append((s["id"], truth, s["expected_class"]))
    return out


@needs_models
@pytest.mark.parametrize("procedure", sorted(PROCS))
def test_nominal_procedure_passes_every_step(procedure, tmp_path):
    rc, record = run(procedure, tmp_path)
    assert set(outcomes(record).values()) == {"PASS"}, outcomes(record)
    assert not wrong_passes(tmp_path, record)
    assert rc == 0
    assert verify_archive(tmp_path).ok


FAULTS = {
    "a320_gear_and_flaps": {"ldg_up": "weak_pull", "flap_2": "gate_stuck", "sb_full": "short_travel"},
    "a320_fcu_autobrake": {"hdg_left_2": "stiff_detent", "ab_med": "stuck"},
    "a320_pedestal_atc": {"key_2": "insufficient_force", "mode_on": "stiff_detent", "alt_rptg_off": "stuck"},
}


@needs_models
@pytest.mark.parametrize("procedure", sorted(FAULTS))
def test_injected_faults_fail_exactly_those_steps(procedure, tmp_path):
    faults = FAULTS[procedure]
    rc, record = run(procedure, tmp_path, *[a for s, f in faults.items() for a in ("--fault", f"{s}={f}")])
    got = outcomes(record)
    assert rc == 1
    for step, outcome in got.items():
        if step in faults:
            assert outcome in ("FAIL", "INCONCLUSIVE"), (step, outcome)
        else:  # never a FAIL for a sound control; an abstention is allowed within the validators' 3 % budget
            assert outcome in ("PASS", "SKIPPED", "INCONCLUSIVE"), (step, outcome)
    assert sum(o == "INCONCLUSIVE" for s, o in got.items() if s not in faults) <= 1, got
    assert not wrong_passes(tmp_path, record)
    skipped = [s for s, o in got.items() if o == "SKIPPED"]
    # a step is only skipped when an earlier faulted step on its own component left it in a state the step cannot
    # start from (unknown, or already where the step would put it)
    steps = {s["id"]: s for s in record["steps"]}
    faulted_components = {steps[f]["component"] for f in faults}
    for s in skipped:
        cause = steps[s].get("cause") or ""
        assert "unknown after step" in cause or "precondition not met" in cause, steps[s]
        assert steps[s]["component"] in faulted_components
    for step in faults:
        if got[step] == "FAIL":
            assert steps[step]["cause"], steps[step]
    assert verify_archive(tmp_path).ok


@needs_models
def test_protective_stop_mid_procedure(tmp_path):
    rc, record = run("a320_gear_and_flaps", tmp_path, "--fault", "flap_2=protective_stop")
    got = outcomes(record)
    order = [s["id"] for s in record["steps"]]
    i = order.index("flap_2")
    assert rc == 3
    assert got["flap_2"] == "ERROR"
    assert all(got[s] == "PASS" for s in order[:i])
    assert all(got[s] == "SKIPPED" for s in order[i + 1:])
    step = next(s for s in record["steps"] if s["id"] == "flap_2")
    assert "protective stop" in step["cause"]
    assert step.get("recording")  # the partial recording is archived
    assert record["complete"] is True
    assert verify_archive(tmp_path).ok


@pytest.mark.parametrize("fault, message", [
    ("protective_stop", "protective stop"),
    ("connection_loss", "connection to the robot lost"),
    ("ft_saturation", "saturated"),
    ("nan_samples", "NaN"),
])
def test_robot_fault_in_first_step_stops_everything_and_keeps_the_evidence(fault, message, tmp_path):
    """No model needed: the fault comes before any verdict."""
    rc, record = run("a320_gear_and_flaps", tmp_path, "--fault", f"ldg_up={fault}")
    got = outcomes(record)
    assert rc == 3
    assert got["ldg_up"] == "ERROR" and set(list(got.values())[1:]) == {"SKIPPED"}
    step = record["steps"][0]
    assert message in step["cause"], step["cause"]
    run_dir = next(p for p in tmp_path.iterdir() if p.is_dir() and not p.name.startswith("."))
    from arto_exec.recording import Recording

    rec = Recording.load(run_dir / step["recording"]["file"])
    assert rec.meta["complete"] is False and len(rec) > 50  # the partial recording up to the trip
    assert rec.meta["tracking"]["approach"]["tracking_error_max_rad"] < 0.1
    assert record["complete"] is True and (run_dir / "report.html").exists()
    assert verify_archive(tmp_path).ok
