"""All benchmarks in one command: one JSON document on stdout, a readable table on stderr.

  .venv/bin/python benchmarks/run_all.py [--quick] [--out docs/benchmarks.json]

Runs the planning, simulator, sim-vs-real and validation benchmarks (each its own script, printing JSON) and times
each demo procedure end to end on the simulator (``arto-exec run``), next to the robot time it represents (the
sum of the recorded approach and actuation times in the archived record).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
PY = sys.executable


def run_json(args: list[str], timeout: float) -> dict:
    t0 = time.perf_counter()
    try:
        out = subprocess.run([PY, *args], cwd=REPO, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return {"error": f"timed out after {timeout:g} s"}
    wall = time.perf_counter() - t0
    if out.returncode != 0:
        return {"error": f"exit {out.returncode}", "stderr_tail": out.stderr[-800:], "wall_s": wall}
    text = out.stdout.strip()
    try:  # a script may print progress first: the JSON document is the last top-level object
        data = json.loads(text[text.index("{"):]) if text.startswith("{") else json.loads(text[text.rindex("\n{") + 1:])
    except (ValueError, json.JSONDecodeError):
        return {"error": "no JSON on stdout", "stdout_tail": text[-800:], "wall_s": wall}
    data.setdefault("wall_s", wall)
    return data


def end_to_end(procedure: Path, archive: Path) -> dict:
    t0 = time.perf_counter()
    out = subprocess.run([str(Path(PY).parent / "arto-exec"), "run", str(procedure), "--archive", str(archive),
                          "--quiet", "--seed", "0"], cwd=REPO, capture_output=True, text=True, timeout=900)
    wall = time.perf_counter() - t0
    runs = sorted(p for p in archive.iterdir() if p.is_dir() and procedure.stem in p.name)
    robot_s = None
    outcomes: dict[str, int] = {}
    if runs:
        record = json.loads((runs[-1] / "record.json").read_text())
        robot_s = 0.0
        for step in record.get("steps", []):
            outcomes[step["outcome"]] = outcomes.get(step["outcome"], 0) + 1
            t = step.get("timings") or {}
            robot_s += float(t.get("approach_robot_s", 0.0)) + float(t.get("actuation_robot_s", 0.0))
    return {"procedure": procedure.name, "exit_code": out.returncode, "wall_s": wall, "robot_time_s": robot_s,
            "speedup": (robot_s / wall) if robot_s else None, "outcomes": outcomes}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="smaller counts (a few minutes instead of ~15)")
    ap.add_argument("--out", type=Path, help="also write the JSON here")
    ap.add_argument("--data-root", help="simulated <type>/train and <type>/test folders (arto_exec.learn.reproduce): "
                    "the validation benchmark then runs on them with the shipped models (default: toy buttons)")
    ap.add_argument("--minirocket-python", help="interpreter with aeon, for the MiniRocket baseline")
    args = ap.parse_args()
    q = args.quick
    validation = ["benchmarks/validation.py", "--latency-n", "50" if q else "200"]
    validation += ["--data-root", args.data_root] if args.data_root else ["--synthetic"]
    validation += ["--minirocket-python", args.minirocket_python] if args.minirocket_python else []
    result: dict = {
        "machine": {"platform": platform.platform(), "python": platform.python_version(), "cpus": os.cpu_count()},
        "date": time.strftime("%Y-%m-%d %H:%M:%S %Z"),
        "planning": run_json(["benchmarks/planning.py", "--repeats", "1" if q else "3"], 1800),
        "simulator": run_json(["benchmarks/simulator.py", "--count", "200" if q else "1000"], 1800),
        "sim_vs_real": run_json(["benchmarks/sim_vs_real.py"], 600),
        "validation": run_json(validation, 3600),
    }
    with tempfile.TemporaryDirectory() as tmp:
        result["end_to_end"] = [end_to_end(p, Path(tmp)) for p in sorted((REPO / "procedures").glob("*.yaml"))]
    doc = json.dumps(result, indent=2, default=str)
    print(doc)
    if args.out:
        args.out.write_text(doc + "\n")
    _table(result)
    return 0


def _table(r: dict) -> None:
    from rich.console import Console
    from rich.table import Table

    t = Table(title="arto-exec benchmarks")
    t.add_column("benchmark")
    t.add_column("figure")
    for name in ("planning", "simulator", "sim_vs_real", "validation"):
        part = r[name]
        if "error" in part:
            t.add_row(name, f"[red]{part['error']}[/red]")
            continue
        flat = {k: v for k, v in _flatten(part).items() if isinstance(v, (int, float)) and not isinstance(v, bool)}
        shown = list(flat.items())[:12]
        t.add_row(name, "\n".join(f"{k} = {v:.4g}" for k, v in shown))
    for e in r["end_to_end"]:
        sp = f"{e['speedup']:.1f}x" if e["speedup"] else "-"
        rt = f"{e['robot_time_s']:.1f}" if e["robot_time_s"] is not None else "-"
        t.add_row(f"e2e {e['procedure']}", f"wall {e['wall_s']:.1f} s, robot {rt} s ({sp}), exit {e['exit_code']}, "
                                           f"{e['outcomes']}")
    Console(stderr=True, width=140).print(t)


def _flatten(d: dict, prefix: str = "") -> dict:
    out = {}
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(_flatten(v, key + "."))
        else:
            out[key] = v
    return out


if __name__ == "__main__":
    sys.exit(main())
