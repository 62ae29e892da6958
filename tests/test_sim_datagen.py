"""``arto-exec simulate``: labelled recordings, the same bytes for the same seed whatever the worker count."""

from __future__ import annotations

import hashlib
from collections import Counter

import pytest

from arto_exec.cli import main
from arto_exec.plugins import get_plugins
from arto_exec.recording import Recording
from arto_exec.robot.sim.datagen import generate

META_KEYS = {"label", "label_meaning", "component_type", "action", "args", "params", "seed", "fault", "backend",
             "sample_rate_hz"}


def digests(folder):
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted(folder.glob("*.npz"))}


def test_simulate_writes_labelled_recordings(tmp_path, capsys):
    rc = main(["simulate", "--component", "switch", "--count", "3", "--seed", "9", "--out", str(tmp_path),
               "--workers", "1"])
    assert rc == 0
    files = sorted(tmp_path.glob("*.npz"))
    assert [f.name for f in files] == ["switch_9_0.npz", "switch_9_1.npz", "switch_9_2.npz"]
    ct = get_plugins().component_types["switch"]
    for f in files:
        rec = Recording.load(f)
        assert META_KEYS <= set(rec.meta)
        assert rec.meta["backend"] == "sim" and rec.meta["sample_rate_hz"] == 500
        assert rec.meta["component_type"] == "switch" and rec.meta["seed"] == 9
        assert rec.meta["label_meaning"] == ct.classes[rec.meta["label"]]
        assert {"component", "mechanism", "robot", "tool", "q0"} <= set(rec.meta["params"])
        assert len(rec) > 500 and rec.t[0] < 0.01 and rec.wrench.shape == (len(rec), 6)


def test_same_seed_same_bytes_for_any_worker_count(tmp_path):
    one, two = tmp_path / "one", tmp_path / "two"
    generate("button", 6, 21, one, balanced=True, workers=1)
    generate("button", 6, 21, two, balanced=True, workers=2)
    assert digests(one) == digests(two)
    assert len(digests(one)) == 6


def test_balanced_set_aims_at_every_class_in_turn(tmp_path):
    generate("speedbrake", 8, 3, tmp_path, balanced=True, workers=2)
    recs = [Recording.load(p) for p in sorted(tmp_path.glob("*.npz"), key=lambda p: int(p.stem.split("_")[-1]))]
    assert [r.meta["intent_class"] for r in recs] == [0, 1, 2, 3, 0, 1, 2, 3]
    labels = Counter(r.meta["label"] for r in recs)
    assert set(labels) == {0, 1, 2, 3}


@pytest.mark.parametrize("argv,field", [
    (["--component", "lamp", "--count", "2"], "--component"),
    (["--component", "button", "--count", "0"], "--count"),
    (["--component", "button", "--count", "2", "--workers", "0"], "--workers"),
])
def test_bad_arguments_are_one_line_errors(tmp_path, capsys, argv, field):
    rc = main(["simulate", *argv, "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and field in err[0]
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())
