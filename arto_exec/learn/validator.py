"""Validators: a trained model turned into calibrated, abstaining verdicts with Grad-CAM evidence.

``ModelValidator.validate`` answers one recording; ``ModelValidator.analyse`` the same for many at once (what
``evaluate`` uses), so the two cannot disagree. ``AbstainingValidator`` is what a type without a usable model gets:
it never guesses.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..recording import Recording
from ..runinfo import Verdict
from ..signals.pipeline import Preprocessed, UnusableRecording, check_recording
from . import plausibility
from .calibration import logits_of, softmax
from .config import preprocess_config
from .dataset import prepare, scaleogram_stack, tensors
from .evidence import write_figure
from .gradcam import combined_time_map, grad_cam
from .metrics import ABSTAIN
from .model_io import TrainedModel
from .ood import input_summary
from .policy import UNKNOWN_COMMAND, decide


@dataclass
class Analysis:
    """One recording through the model: the verdict-to-be and what it rests on."""

    predicted: int  # ABSTAIN when the rule abstains
    raw: int  # the network's argmax
    probabilities: np.ndarray
    reason: str | None
    feature_distance: float
    input_distance: float
    prep: Preprocessed | None


class AbstainingValidator:
    """Every verdict INCONCLUSIVE with the same reason (no model shipped, hash mismatch, unreadable model)."""

    def __init__(self, type_name: str, reason: str, model_dir: Path | None = None) -> None:
        self.type_name = type_name
        self.reason = reason
        self.model_dir = model_dir

    def validate(self, recording: Recording, *, component: Any = None, expected_class: int | None = None,
                 evidence_dir: Path | None = None) -> Verdict:
        return Verdict(None, "", 0.0, abstain_reason=self.reason, model=self.info())

    def info(self) -> dict[str, Any]:
        return {"type": self.type_name, "version": None, "sha256": None, "metrics": {}, "thresholds": {},
                "model_dir": str(self.model_dir) if self.model_dir else None, "abstains": self.reason}


class ModelValidator:
    def __init__(self, model: TrainedModel, model_dir: Path | None = None) -> None:
        self.model = model
        self.model_dir = model_dir
        self.cfg = model.config
        self.pcfg = preprocess_config(self.cfg)
        self.success = [int(c) for c in self.cfg["success_classes"]]
        self.gradcam_pooling = self.cfg.get("gradcam", "max")

    # ---- batch ----------------------------------------------------------------------------------------------
    def analyse(self, recs: list[Recording], commanded: list[int]) -> list[Analysis]:
        """``commanded``: the expected class per recording (UNKNOWN_COMMAND where not known)."""
        out: list[Analysis | None] = [None] * len(recs)
        usable = []
        for i, r in enumerate(recs):
            reason = self._refuse(r)
            if reason:
                out[i] = Analysis(ABSTAIN, ABSTAIN, np.zeros(len(self.model.classes)), reason, np.nan, np.nan, None)
            else:
                usable.append(i)
        if usable:
            X, preps = prepare([recs[i] for i in usable], self.pcfg)
            Xs = self.model.scaler.transform(X)
            xt, st = tensors(Xs, scaleogram_stack(X, self.cfg))
            # one recording at a time: batched convolutions round differently, and a verdict must not depend on
            # what else was validated with it (revalidation of a run gives the same confidences, bit for bit)
            logits, feats = logits_of(self.model.net, xt, st, batch=1)
            probs = softmax(logits, self.model.temperature)
            fd = self.model.ood_feature.distance(feats)
            idist = self.model.ood_input.distance(input_summary(Xs))
            cmd = np.array([commanded[i] for i in usable])
            raw = probs.argmax(axis=1)
            # an unknown command is taken to be the claimed success when the claim is one (strictest bar)
            cmd = np.where(cmd == UNKNOWN_COMMAND, np.where(np.isin(raw, self.success), raw, -3), cmd)
            pred, reasons = decide(probs, fd, idist, cmd, self.model.thresholds)
            for j, i in enumerate(usable):
                out[i] = Analysis(int(pred[j]), int(raw[j]), probs[j], reasons[j], float(fd[j]), float(idist[j]),
                                  preps[j])
        return out  # type: ignore[return-value]

    def _refuse(self, rec: Recording) -> str | None:
        t = rec.meta.get("component_type")
        if t is not None and t != self.model.type_name:
            return f"recording is of component type {t!r}, this validator is for {self.model.type_name!r}"
        try:
            check_recording(rec)
        except UnusableRecording as exc:
            return str(exc)
        return None

    # ---- one verdict ----------------------------------------------------------------------------------------
    def validate(self, recording: Recording, *, component: Any = None, expected_class: int | None = None,
                 evidence_dir: Path | None = None) -> Verdict:
        cmd = UNKNOWN_COMMAND if expected_class is None else int(expected_class)
        a = self.analyse([recording], [cmd])[0]
        classes = self.model.classes
        evidence: dict[str, Any] = {"feature_distance": a.feature_distance, "input_distance": a.input_distance}
        if a.raw != ABSTAIN:
            evidence["network_class"] = a.raw
            evidence.update(self._explain(recording, a, evidence_dir))
        probs = [float(p) for p in a.probabilities]
        if a.predicted == ABSTAIN:
            conf = float(a.probabilities.max()) if a.raw != ABSTAIN else 0.0
            return Verdict(None, "", conf, abstain_reason=a.reason, probabilities=probs, evidence=evidence,
                           model=self.provenance())
        return Verdict(a.predicted, classes.get(a.predicted, f"class {a.predicted}"),
                       float(a.probabilities[a.predicted]), probabilities=probs, evidence=evidence,
                       model=self.provenance())

    def _explain(self, rec: Recording, a: Analysis, evidence_dir: Path | None) -> dict[str, Any]:
        prep = a.prep
        assert prep is not None
        xs = self.model.scaler.transform(prep.x)[None]
        xt, st = tensors(xs, scaleogram_stack(prep.x[None], self.cfg))
        cams, _ = grad_cam(self.model.net, xt, st, a.raw, self.gradcam_pooling)
        tmap = combined_time_map(cams)
        ev: dict[str, Any] = {"gradcam": self.gradcam_pooling, "input_window": list(prep.window)}
        if prep.transient is not None:
            ev["transient"] = {"start": prep.transient.start, "stop": prep.transient.stop,
                               "rule": prep.transient.rule, "indices": list(prep.transient.indices)}
        if len(tmap):
            ev["plausibility"] = plausibility.check(tmap, prep.x, prep.noise_std, a.raw, self.success)
        if evidence_dir is not None and cams:
            name = _evidence_name(rec)
            verdict = "abstains" if a.predicted == ABSTAIN else f"class {a.predicted}"
            title = (f"{self.model.type_name}: {verdict} (network: {a.raw} {self.model.classes.get(a.raw, '')}, "
                     f"p={a.probabilities[a.raw]:.3f}); Grad-CAM {self.gradcam_pooling}")
            region = ev.get("plausibility", {}).get("event_region")
            write_figure(Path(evidence_dir) / name, prep.x, list(self.cfg["channels"]), cams, title,
                         tuple(region) if region else None, self.pcfg.gains)
            ev["figure"] = name
        return ev

    def provenance(self) -> dict[str, Any]:
        return {"type": self.model.type_name, "version": self.model.extra.get("version"),
                "sha256": self.model.sha256}

    def info(self) -> dict[str, Any]:
        return {**self.provenance(), "model_dir": str(self.model_dir) if self.model_dir else None,
                "architecture": self.cfg["architecture"], "parameters": self.model.net.parameter_count(),
                "metrics": self.model.extra.get("metrics", {}), "thresholds": self.model.thresholds,
                "temperature": self.model.temperature, "gradcam": self.gradcam_pooling,
                "training_data": self.model.extra.get("training_data", {})}


def _evidence_name(rec: Recording) -> str:
    for key in ("step_id", "file"):
        if rec.meta.get(key):
            stem = Path(str(rec.meta[key])).stem
            attempt = rec.meta.get("attempt")
            return f"{stem}_a{attempt}.gradcam.png" if attempt else f"{stem}.gradcam.png"
    digest = hashlib.sha256(np.ascontiguousarray(rec.wrench).tobytes()).hexdigest()[:12]
    return f"rec_{digest}.gradcam.png"

