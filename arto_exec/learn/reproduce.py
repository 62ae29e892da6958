"""Rebuild the shipped models from simulator data: simulate -> train -> evaluate on a fresh seed -> models/<type>.

    .venv/bin/python -m arto_exec.learn.reproduce --work /tmp/arto_data [--types button,knob] [--count 1500]

Training data uses seed ``--seed`` (default 1000 + type index), the test set ``--test-seed`` (2000 + index), never
used in training. Writes ``models/<type>/`` (or ``--models``) and ``<work>/summary.json`` with every evaluation.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

TYPES = ("button", "switch", "knob", "flap", "ldg", "speedbrake")
REPO = Path(__file__).resolve().parents[2]


def _cli(*args: str) -> str:
    cmd = [sys.executable, "-m", "arto_exec.cli", *args]
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        raise SystemExit(f"failed ({p.returncode}): {' '.join(cmd)}\n{p.stderr.strip()}")
    return p.stdout


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m arto_exec.learn.reproduce")
    ap.add_argument("--work", type=Path, required=True, help="folder for the simulated data (outside the repo)")
    ap.add_argument("--types", default=",".join(TYPES))
    ap.add_argument("--count", type=int, default=1500, help="training recordings per type (60/20/20 inside)")
    ap.add_argument("--test-count", type=int, default=600)
    ap.add_argument("--models", type=Path, default=REPO / "models")
    ap.add_argument("--skip-simulate", action="store_true", help="reuse data already in --work")
    args = ap.parse_args(argv)
    summary = {}
    for name in args.types.split(","):
        i = TYPES.index(name) if name in TYPES else len(TYPES)
        train_dir, test_dir = args.work / name / "train", args.work / name / "test"
        if not args.skip_simulate:
            _cli("simulate", "--component", name, "--count", str(args.count), "--seed", str(1000 + i),
                 "--out", str(train_dir), "--balanced")
            _cli("simulate", "--component", name, "--count", str(args.test_count), "--seed", str(2000 + i),
                 "--out", str(test_dir), "--balanced")
        train = json.loads(_cli("train", "--component", name, "--data", str(train_dir), "--out",
                                str(args.models / name), "--json"))
        ev = json.loads(_cli("evaluate", "--component", name, "--data", str(test_dir), "--model",
                             str(args.models / name), "--json"))
        meta_path = args.models / name / "metadata.json"
        meta = json.loads(meta_path.read_text())
        meta["evaluation"] = {"data": f"arto-exec simulate --component {name} --count {args.test_count} "
                                      f"--seed {2000 + i} --balanced", **ev}
        meta_path.write_text(json.dumps(meta, indent=2, sort_keys=True) + "\n")
        summary[name] = {"training_seed": 1000 + i, "test_seed": 2000 + i, "train": train, "evaluation": ev}
        print(json.dumps({name: {k: ev[k] for k in ("macro_f1", "false_pass_rate", "inconclusive_rate")}}),
              flush=True)
    (args.work / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
