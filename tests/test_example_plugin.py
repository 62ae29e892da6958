"""The example third-party plugin in examples/guarded_button: installed with pip, found through its entry point,
simulated, trained and run in a procedure — the path a plugin author follows."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from repo_paths import REPO

EXAMPLE = REPO / "examples" / "guarded_button"
ARTO = [sys.executable, "-m", "arto_exec.cli"]


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    target = tmp_path_factory.mktemp("site")
    out = subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--no-build-isolation",
                          "--target", str(target), str(EXAMPLE)], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    return target


def arto(site: Path, *args: str, timeout: float = 600) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(site), os.environ.get("PYTHONPATH", "")])}
    return subprocess.run([*ARTO, *args], capture_output=True, text=True, env=env, cwd=REPO, timeout=timeout)


def test_installed_plugin_is_listed_with_its_taxonomy(site):
    out = arto(site, "plugins", "--json")
    assert out.returncode == 0, out.stderr
    data = json.loads(out.stdout)
    plugin = next(p for p in data["plugins"] if p["name"] == "guarded_button")
    assert plugin["version"] == "arto-guarded-button 0.1.0"
    ct = next(t for t in data["component_types"] if t["name"] == "guarded_button")
    assert ct["faults"]["off_bore"] == 0 and ct["classes"]["1"] == "pressed"


def test_simulate_train_and_run_a_procedure_with_it(site, tmp_path):
    data, models, archive = tmp_path / "data", tmp_path / "models", tmp_path / "reports"
    out = arto(site, "simulate", "--component", "guarded_button", "--count", "160", "--seed", "11",
               "--out", str(data), "--balanced")
    assert out.returncode == 0, out.stderr
    assert len(list(data.glob("*.npz"))) == 160
    out = arto(site, "train", "--component", "guarded_button", "--data", str(data), "--out",
               str(models / "guarded_button"), "--set", "training.epochs=20", "--json")
    assert out.returncode == 0, out.stderr
    proc = EXAMPLE / "procedures" / "guarded_buttons.yaml"
    out = arto(site, "check", str(proc))
    assert out.returncode == 0, out.stderr
    out = arto(site, "run", str(proc), "--models", str(models), "--archive", str(archive), "--quiet",
               "--fault", "eng2_on=off_bore")
    assert out.returncode == 1, out.stdout + out.stderr  # the faulted step cannot PASS
    run_dir = next(p for p in archive.iterdir() if p.is_dir() and not p.name.startswith("."))
    steps = {s["id"]: s for s in json.loads((run_dir / "record.json").read_text())["steps"]}
    assert steps["eng2_on"]["outcome"] in ("FAIL", "INCONCLUSIVE")
    assert steps["eng1_on"]["outcome"] in ("PASS", "INCONCLUSIVE")
    assert steps["eng1_on"]["recording"] and steps["eng2_on"]["recording"]
    assert arto(site, "reports", "verify", "--archive", str(archive)).returncode == 0
