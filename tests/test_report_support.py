"""Run folders for the report and archive tests, written the way the sequencer writes them (no tests here).

``make_run`` writes ``runlog.jsonl`` with ``arto_exec.runlog.RunLog``, recordings with
``arto_exec.recording.Recording`` and a Grad-CAM-like evidence PNG, for five steps covering every outcome. The
verdicts come from ``ThresholdValidator``, a deterministic validator (a test double of the CNN validators): it
reads the press depth off the recorded force, so ``revalidate`` can be checked for identical verdicts.
"""

from __future__ import annotations

import struct
import zlib
from pathlib import Path
from typing import Any

import numpy as np
from repo_paths import COCKPIT

from arto_exec.plugins import Plugins, hookimpl
from arto_exec.procedure.model import file_sha256
from arto_exec.recording import Recording
from arto_exec.runinfo import Outcome, StepResult, Verdict
from arto_exec.runlog import RUNLOG_NAME, RunLog

MODEL_SHA = "5" * 64
PROCEDURE_ID = "demo_autobrake"
REQUIREMENTS = [{"id": "AB-01", "text": "The autobrake push-buttons latch when pressed"},
                {"id": "FCU-01", "text": "The FCU knobs click through their detents"},
                {"id": "LDG-01", "text": "The landing gear lever unlocks and travels"}]
# step id, component, type, action, requirement, peak force [N] (None: fault mid-action), outcome
STEPS = [
    ("ab_lo", "AUTOBRAKE_LO", "button", "press", "AB-01", -12.0, "PASS"),
    ("ab_med", "AUTOBRAKE_MED", "button", "press", "AB-01", -3.0, "FAIL"),
    ("spd_up_1", "FCU_SPD", "knob", "rotate", "FCU-01", -8.3, "INCONCLUSIVE"),
    ("alt_up_3", "FCU_ALT", "knob", "rotate", "FCU-01", None, "ERROR"),
    ("ab_max", "AUTOBRAKE_MAX", "button", "press", "AB-01", None, "SKIPPED"),
]


class ThresholdValidator:
    """Class 1 when the press went deeper than 8 N, confidence from the distance to that threshold."""

    def __init__(self, type_name: str, sha256: str = MODEL_SHA) -> None:
        self.type_name = type_name
        self.sha256 = sha256

    def validate(self, recording, *, component=None, expected_class=None, evidence_dir=None) -> Verdict:
        peak = float(recording.wrench[:, 2].min())
        cls = int(peak < -8.0)
        conf = float(0.5 + 0.5 * np.tanh(abs(peak + 8.0) / 2.0))
        if conf < 0.8:
            return Verdict(None, "", conf, abstain_reason=f"low confidence ({conf:.2f} < 0.80)")
        return Verdict(cls, {0: "not actuated", 1: "actuated"}[cls], conf, model=self.info())

    def info(self) -> dict[str, Any]:
        return {"type": self.type_name, "version": "1", "sha256": self.sha256, "metrics": {"f1": 0.99}}


class ThresholdValidatorPlugin:
    def __init__(self, sha256: str = MODEL_SHA) -> None:
        self.sha256 = sha256

    @hookimpl
    def arto_validator(self, component_type, model_dir):
        return ThresholdValidator(component_type.name, self.sha256)


def plugins_with_validator(sha256: str = MODEL_SHA) -> Plugins:
    plugins = Plugins()
    plugins.register(ThresholdValidatorPlugin(sha256), "threshold_validator")
    return plugins


def png(width: int = 96, height: int = 48, seed: int = 0) -> bytes:
    """A small real PNG (RGB gradient with a seeded stripe), so the HTML embeds a decodable image."""
    rng = np.random.default_rng(seed)
    x = np.linspace(0, 255, width, dtype=np.uint8)
    img = np.zeros((height, width, 3), dtype=np.uint8)
    img[..., 0] = x
    img[..., 2] = 255 - x
    img[:, int(rng.integers(0, width)), 1] = 255
    raw = b"".join(b"\x00" + img[r].tobytes() for r in range(height))

    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)

    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0))
            + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))


def recording(peak: float, rng: np.random.Generator, n: int = 600, meta: dict | None = None) -> Recording:
    t = np.arange(n) * 0.002
    wrench = rng.normal(0.0, 0.05, (n, 6))
    wrench[:, 2] += peak * np.exp(-(((t - t[n // 2]) / 0.15) ** 2))
    pose = np.tile([-0.3, 0.6, 0.4, 0.0, 3.14, 0.0], (n, 1))
    return Recording(t=t, tcp_pose=pose, wrench=wrench, q=np.zeros((n, 6)), meta=meta or {})


def make_run(work: Path, *, run_id: str = "r0000001", seed: int = 7, finished: bool = True,
             stop_after: int | None = None, procedure_file: Path | None = None,
             figure_steps: tuple[str, ...] = ("ab_lo",), validator: ThresholdValidator | None = None,
             procedure_id: str = PROCEDURE_ID) -> Path:
    """Write a run folder. ``stop_after``: only that many steps get results (the run then stops without
    run_finished when ``finished`` is False, as a killed run does: the next step is left started)."""
    work = Path(work)
    rng = np.random.default_rng(seed)
    proc_file = procedure_file or _procedure_file(work.parent)
    validator = validator or ThresholdValidator("any")
    log = RunLog(work / RUNLOG_NAME)
    log.write("run_started", run_id=run_id,
              procedure={"id": procedure_id, "title": "Autobrake and FCU demo", "file": str(proc_file),
                         "sha256": file_sha256(proc_file), "requirements": REQUIREMENTS,
                         "steps": [{"id": s[0], "action": s[3], "component": s[1], "args": {}, "expect": "success",
                                    "requirement": s[4], "note": "", "retries": 1 if s[0] == "spd_up_1" else 0}
                                   for s in STEPS]},
              cockpit={"id": "a320_single_seat", "title": "A320 single seat", "file": str(COCKPIT),
                       "sha256": file_sha256(COCKPIT)},
              station={"backend": "sim", "robot": {"model": "UR5e", "serial": "sim-0001", "controller": "sim"},
                       "software": "arto-exec", "software_version": "0.1.0", "git_commit": "abc123", "host": "bench"},
              operator="J. Tester", seed=seed, faults={"ab_med": "stiff_spring"}, options={"speed_factor": 0.25})
    log.write("preflight", steps={s[0]: {"path_length_rad": 1.0 + i, "min_clearance_m": 0.05} for i, s in
                                  enumerate(STEPS)})
    log.write("model_used", component_type="button", model=validator.info() | {"type": "button"})
    log.write("model_used", component_type="knob", model=validator.info() | {"type": "knob"})
    aborted = False
    for i, (sid, comp, ctype, action, req, peak, outcome) in enumerate(STEPS):
        if stop_after is not None and i >= stop_after:
            if not finished:
                log.write("step_started", step_id=sid, attempt=1)
                log.close()
                return work
            break
        res = StepResult(step_id=sid, outcome=Outcome(outcome), component=comp, action=action, requirement=req,
                         expected_class=None if outcome == "SKIPPED" else 1, state_before="off")
        if outcome == "SKIPPED":
            res.cause = "run aborted"
            log.write("step_finished", step_id=sid, result=res.to_dict())
            continue
        attempts = 2 if outcome == "INCONCLUSIVE" else 1
        earlier = []
        for attempt in range(1, attempts + 1):
            log.write("step_started", step_id=sid, attempt=attempt)
            rec = recording(peak if peak is not None else -2.0, rng,
                            meta={"step_id": sid, "attempt": attempt, "component": comp, "component_type": ctype})
            rel = f"recordings/{sid}_a{attempt}.npz"
            sha = rec.save(work / rel)
            log.write("recording_saved", step_id=sid, attempt=attempt, file=rel, sha256=sha, samples=len(rec))
            res.attempt, res.recording, res.recording_sha256 = attempt, rel, sha
            res.timings = {"planning_s": 0.01, "actuation_s": 1.2, "total_s": 2.5}
            res.planning = {"path_length_rad": 1.0 + i}
            if outcome == "ERROR":
                res.cause = "protective stop raised by the controller mid-action"
                break
            v = validator.validate(rec, expected_class=1)
            res.class_index, res.class_label, res.confidence = v.class_index, v.class_label or None, v.confidence
            res.abstain_reason = v.abstain_reason
            if v.abstain_reason:
                res.outcome = Outcome.INCONCLUSIVE
                res.cause = f"validator abstained: {v.abstain_reason}"
            else:
                res.outcome = Outcome.PASS if v.class_index == 1 else Outcome.FAIL
                res.cause = None if res.outcome is Outcome.PASS else "not pressed (pressed the frame)"
            if sid in figure_steps:
                fig = work / "evidence" / f"{sid}_a{attempt}.gradcam.png"
                fig.parent.mkdir(parents=True, exist_ok=True)
                fig.write_bytes(png(seed=i))
                res.evidence = {"figure": fig.name, "gradcam": "max"}  # named relative to the evidence folder
            if attempt < attempts:
                earlier.append(res.to_dict())
        res.attempts = earlier
        assert res.outcome.value == outcome, (sid, res.outcome, outcome)
        log.write("step_finished", step_id=sid, result=res.to_dict())
        aborted = aborted or outcome == "ERROR"
    if finished:
        summary = {o.value: sum(s[6] == o.value for s in STEPS[:stop_after]) for o in Outcome}
        log.write("run_finished", exit_code=3 if aborted else 1, summary=summary, aborted=aborted,
                  reason="step alt_up_3 ended in ERROR: protective stop" if aborted else None)
    log.close()
    return work


def _procedure_file(folder: Path) -> Path:
    path = Path(folder) / f"{PROCEDURE_ID}.yaml"
    if not path.exists():
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text("schema_version: 1\nid: demo_autobrake\ntitle: Autobrake and FCU demo\n", encoding="utf-8")
    return path
