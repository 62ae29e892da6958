"""The paper's four network families on the same data (JSON on stdout): FF_ANN, multi-branch 1D-CNN, 2D-CNN on
CWT scaleograms, hybrid. Per family: macro F1, false-pass and INCONCLUSIVE rates on the test folder, training time
and parameter count, each from ``arto-exec train --arch A`` and ``arto-exec evaluate`` (the commands a user runs).

    .venv/bin/python benchmarks/architectures.py --data-root /tmp/arto_data --type button [--archs ff,1d,2d,hybrid]

``--data-root`` holds ``<type>/train`` and ``<type>/test`` (``python -m arto_exec.learn.reproduce`` makes them).
The reproduce tuning of the type (``reproduce.TUNING``) is applied to every family, seed 0, 2 threads.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from arto_exec.learn.reproduce import tuning_args  # noqa: E402


def cli(*args: str) -> str:
    p = subprocess.run([sys.executable, "-m", "arto_exec.cli", *args], capture_output=True, text=True, cwd=REPO)
    if p.returncode not in (0, 1):
        raise SystemExit(f"arto-exec {' '.join(args)} failed ({p.returncode}): {p.stderr.strip()[-2000:]}")
    return p.stdout


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--data-root", required=True)
    ap.add_argument("--type", default="button")
    ap.add_argument("--archs", default="ff,1d,2d,hybrid")
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args()
    root = Path(a.data_root) / a.type
    out: dict = {"benchmark": "arto-exec architectures", "type": a.type, "seed": a.seed, "cpu_count": os.cpu_count(),
                 "train": str(root / "train"), "test": str(root / "test"), "families": {}}
    with tempfile.TemporaryDirectory() as tmp:
        for arch in a.archs.split(","):
            model = Path(tmp) / arch
            t0 = time.perf_counter()
            tr = json.loads(cli("train", "--component", a.type, "--data", str(root / "train"), "--out", str(model),
                                "--arch", arch, "--seed", str(a.seed), "--threads", "2", *tuning_args(a.type),
                                "--json"))
            wall = time.perf_counter() - t0
            ev = json.loads(cli("evaluate", "--component", a.type, "--data", str(root / "test"), "--model",
                                str(model), "--json"))
            out["families"][arch] = {
                "macro_f1": ev["macro_f1"], "per_class_f1": ev["per_class_f1"],
                "false_pass_rate": ev["false_pass_rate"], "false_pass_count": ev["false_pass_count"],
                "inconclusive_rate": ev["inconclusive_rate"],
                "with_program_evidence": ev.get("with_program_evidence"),
                "parameters": tr.get("parameters"), "train_wall_s": round(wall, 1),
                "epochs": tr.get("epochs"), "n_test": ev["n"]}
            print(f"{arch}: F1 {ev['macro_f1']:.3f} false pass {ev['false_pass_rate']:.4f} "
                  f"INCONCLUSIVE {ev['inconclusive_rate']:.3f} train {wall:.0f} s", file=sys.stderr)
    print(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
