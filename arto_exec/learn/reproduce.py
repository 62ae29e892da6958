"""Rebuild the shipped models from simulator data: simulate -> train -> evaluate on a fresh seed -> models/<type>.

    .venv/bin/python -m arto_exec.learn.reproduce --work /tmp/arto_data [--types button,knob] [--count N]
    .venv/bin/python -m arto_exec.learn.reproduce --check        # are the shipped models from today's simulator?

Training data uses seed 1000 + type index, the test set 2000 + index (never used in training), both
``--balanced``. Each data folder gets a ``provenance.json`` (the simulate command, the label counts and the sha256
of the simulator sources, taken before and after simulating: a simulator edited meanwhile makes the run simulate
again). ``arto-exec train`` copies it into the model's ``training_data``. Writes ``models/<type>/`` (or
``--models``) and ``<work>/summary.json`` with every evaluation.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from collections import Counter
from pathlib import Path
from typing import Any

from .provenance import changed_files, read_provenance, simulator_sources, write_provenance

TYPES = ("button", "switch", "knob", "flap", "ldg", "speedbrake")
# Keys the built-in plugins declare (so TYPE_DEFAULTS cannot change them) whose values do not fit the simulated
# programs: the paper's target lengths cut off the end of many simulated actions (the release of an LDG lever,
# the second position of a switch), see docs/validators.md. Passed to ``arto-exec train`` as --set KEY=JSON and
# recorded in the model's configuration; once a plugin declares the value itself its entry here changes nothing.
TUNING: dict[str, dict[str, Any]] = {
    "switch": {"target_length": 3500},
    "knob": {"target_length": 4000},
    "flap": {"target_length": 3000},
    "ldg": {"target_length": 4200},
    "speedbrake": {"target_length": 4400},
}
# Training recordings per type (``--count`` overrides): button and knob abstained on 3.3 % and 3.7 % of fresh
# recordings when trained on 1500, 1.2 % and 1.5 % on 3000 (docs/validators.md)
COUNTS: dict[str, int] = {"button": 3000, "knob": 3000}
DEFAULT_COUNT = 1500
REPO = Path(__file__).resolve().parents[2]
TRAIN_SEED_BASE, TEST_SEED_BASE = 1000, 2000
SIMULATE_TRIES = 3


def _cli(*args: str) -> str:
    cmd = [sys.executable, "-m", "arto_exec.cli", *args]
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        raise SystemExit(f"failed ({p.returncode}): {' '.join(cmd)}\n{p.stderr.strip()}")
    return p.stdout


def tuning_args(name: str) -> list[str]:
    return [a for k, v in sorted(TUNING.get(name, {}).items()) for a in ("--set", f"{k}={json.dumps(v)}")]


def seeds(name: str) -> tuple[int, int]:
    i = TYPES.index(name) if name in TYPES else len(TYPES)
    return TRAIN_SEED_BASE + i, TEST_SEED_BASE + i


def label_counts(folder: Path) -> dict[str, int]:
    from ..recording import Recording

    labels = Counter(Recording.load(f).label for f in sorted(Path(folder).glob("*.npz")))
    return {str(k): n for k, n in sorted(labels.items())}


def simulate(name: str, count: int, seed: int, out: Path, workers: int) -> dict[str, Any]:
    """Simulate into ``out`` (emptied first) and write its provenance; again if the simulator changed meanwhile."""
    argv = ["simulate", "--component", name, "--count", str(count), "--seed", str(seed), "--out", str(out),
            "--balanced", "--workers", str(workers)]
    for _ in range(SIMULATE_TRIES):
        before = simulator_sources()
        for f in out.glob("*.npz") if out.is_dir() else ():
            f.unlink()
        _cli(*argv)
        after = simulator_sources()
        if before["sha256"] == after["sha256"]:
            info = {"command": "arto-exec " + " ".join(argv[:-2]), "component_type": name, "count": count,
                    "seed": seed, "balanced": True, "label_counts": label_counts(out),
                    "simulator_sources": after}
            write_provenance(out, info)
            return info
        print(f"{name}: the simulator changed while simulating ({changed_files(before, after)}); again",
              file=sys.stderr, flush=True)
    raise SystemExit(f"{name}: the simulator sources kept changing during {SIMULATE_TRIES} simulations")


def check(models: Path, types: list[str]) -> dict[str, Any]:
    """Per type: whether the model's training data came from the current simulator sources."""
    now = simulator_sources()
    out: dict[str, Any] = {"simulator_sha256": now["sha256"], "types": {}}
    for name in types:
        meta_path = models / name / "metadata.json"
        if not meta_path.is_file():
            out["types"][name] = {"current": False, "reason": "no model"}
            continue
        prov = json.loads(meta_path.read_text()).get("training_data", {}).get("provenance")
        if not prov:
            out["types"][name] = {"current": False, "reason": "no provenance recorded"}
            continue
        rec = prov["simulator_sources"]
        out["types"][name] = {"current": rec["sha256"] == now["sha256"], "recorded": rec["sha256"],
                              "changed_files": changed_files(rec, now)}
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m arto_exec.learn.reproduce")
    ap.add_argument("--work", type=Path, help="folder for the simulated data (outside the repo)")
    ap.add_argument("--types", default=",".join(TYPES))
    ap.add_argument("--count", type=int, help="training recordings per type (60/20/20 inside; default: COUNTS, "
                    f"else {DEFAULT_COUNT})")
    ap.add_argument("--test-count", type=int, default=600)
    ap.add_argument("--workers", type=int, default=2, help="simulation worker processes")
    ap.add_argument("--models", type=Path, default=REPO / "models")
    ap.add_argument("--skip-simulate", action="store_true",
                    help="reuse the data in --work (refused when it is not from the current simulator sources)")
    ap.add_argument("--check", action="store_true", help="only report whether the models match the simulator")
    args = ap.parse_args(argv)
    types = args.types.split(",")
    if args.check:
        res = check(args.models, types)
        print(json.dumps(res, indent=2))
        return 0 if all(t["current"] for t in res["types"].values()) else 1
    if args.work is None:
        ap.error("--work is needed to simulate and train")
    summary_path = args.work / "summary.json"
    summary = json.loads(summary_path.read_text()) if summary_path.is_file() else {}
    for name in types:
        train_seed, test_seed = seeds(name)
        train_dir, test_dir = args.work / name / "train", args.work / name / "test"
        if args.skip_simulate:
            now = simulator_sources()["sha256"]
            for d in (train_dir, test_dir):
                prov = read_provenance(d)
                if prov is None or prov["simulator_sources"]["sha256"] != now:
                    raise SystemExit(f"{d}: not simulated from the current simulator sources; simulate again")
        else:
            simulate(name, args.count or COUNTS.get(name, DEFAULT_COUNT), train_seed, train_dir, args.workers)
            simulate(name, args.test_count, test_seed, test_dir, args.workers)
        train = json.loads(_cli("train", "--component", name, "--data", str(train_dir), "--out",
                                str(args.models / name), "--seed", "0", "--threads", "2", *tuning_args(name),
                                "--json"))
        ev = json.loads(_cli("evaluate", "--component", name, "--data", str(test_dir), "--model",
                             str(args.models / name), "--json"))
        meta_path = args.models / name / "metadata.json"
        meta = json.loads(meta_path.read_text())
        test_prov = read_provenance(test_dir)
        meta["evaluation"] = {"data": test_prov["command"], "data_provenance": test_prov,
                              **{k: v for k, v in ev.items() if k != "model"}}
        meta_path.write_text(json.dumps(meta, indent=2, sort_keys=True) + "\n")
        summary[name] = {"training_seed": train_seed, "test_seed": test_seed, "train": train, "evaluation": ev}
        print(json.dumps({name: {k: ev[k] for k in ("macro_f1", "false_pass_rate", "inconclusive_rate")},
                          "train_s": round(train["timings"]["total_s"], 1)}), flush=True)
        summary_path.parent.mkdir(parents=True, exist_ok=True)
        summary_path.write_text(json.dumps(summary, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
