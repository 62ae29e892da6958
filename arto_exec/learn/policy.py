"""The abstention rule and how its thresholds are chosen on validation data.

A verdict is given only when the recording looks like the training data (both distance checks), the calibrated
probability of the predicted class reaches ``confidence``, and, when the predicted class is the commanded success
(a PASS), that probability reaches ``pass_confidence``, which is chosen to hold the validation false-pass rate down.
A wrong FAIL costs a re-test; a wrong PASS certifies a broken control, hence the stricter bar for passes.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .metrics import ABSTAIN

UNKNOWN_COMMAND = -2  # the recording does not say which success was commanded


def resolve_commanded(commanded: np.ndarray, y_true: np.ndarray, y_pred: np.ndarray, success: list[int]
                      ) -> np.ndarray:
    """Fill unknown commands pessimistically: a true success was commanded as itself; for a true failure the
    command is taken to be whichever success the validator claimed, so any claimed success counts as a false
    pass."""
    c = np.asarray(commanded, dtype=int).copy()
    for i in np.flatnonzero(c == UNKNOWN_COMMAND):
        if y_true[i] in success:
            c[i] = y_true[i]
        else:
            c[i] = y_pred[i] if y_pred[i] in success else success[0]
    return c


def decide(probs: np.ndarray, feat_dist: np.ndarray, input_dist: np.ndarray, commanded: np.ndarray,
           thresholds: dict[str, float]) -> tuple[np.ndarray, list[str | None]]:
    """Predicted class per recording (ABSTAIN where the rule abstains) and the abstention reasons."""
    pred = probs.argmax(axis=1)
    conf = probs.max(axis=1)
    out = pred.copy()
    reasons: list[str | None] = []
    for i in range(len(pred)):
        r = None
        if input_dist[i] > thresholds["ood_input"]:
            r = (f"out of distribution: input statistics distance {input_dist[i]:.1f} exceeds "
                 f"{thresholds['ood_input']:.1f} (the model has not seen recordings like this)")
        elif feat_dist[i] > thresholds["ood_feature"]:
            r = (f"out of distribution: feature distance {feat_dist[i]:.1f} exceeds {thresholds['ood_feature']:.1f} "
                 "(unlike every class in the training data)")
        elif conf[i] < thresholds["confidence"]:
            r = f"confidence {conf[i]:.3f} below the threshold {thresholds['confidence']:.3f}"
        elif pred[i] == commanded[i] and conf[i] < thresholds["pass_confidence"]:
            r = (f"confidence {conf[i]:.3f} in the commanded class is below the pass threshold "
                 f"{thresholds['pass_confidence']:.3f}")
        if r is not None:
            out[i] = ABSTAIN
        reasons.append(r)
    return out, reasons


def choose_thresholds(probs: np.ndarray, labels: np.ndarray, commanded: np.ndarray, feat_dist: np.ndarray,
                      input_dist: np.ndarray, policy: dict[str, Any], success: list[int]) -> dict[str, Any]:
    """Thresholds from the validation split (calibrated ``probs``).

    Distances: the ``ood_quantile`` of the validation distances. ``confidence``: ``confidence_floor``.
    ``pass_confidence``: the smallest value >= ``pass_floor`` at which no validation recording is a false pass; if
    that would abstain on more than ``max_inconclusive`` of them, the smallest meeting ``false_pass_target``.
    """
    q = float(policy["ood_quantile"])
    margin = float(policy.get("ood_margin", 1.05))
    th: dict[str, Any] = {
        "ood_feature": float(np.quantile(feat_dist, q)) * margin,
        "ood_input": float(np.quantile(input_dist, q)) * margin,
        "confidence": float(policy["confidence_floor"]),
    }
    pred = probs.argmax(axis=1)
    cmd = resolve_commanded(commanded, labels, pred, success)
    conf = probs.max(axis=1)
    risky = (labels != cmd) & (pred == cmd) & (feat_dist <= th["ood_feature"]) & (input_dist <= th["ood_input"])
    at_risk = max(int(np.sum(labels != cmd)), 1)
    floor = float(policy["pass_floor"])
    wrong = np.sort(conf[risky])  # confidences of the would-be false passes, ascending

    def above(k: int) -> float:  # smallest threshold letting at most k of them through
        return floor if len(wrong) <= k else max(floor, float(np.nextafter(wrong[len(wrong) - k - 1], 2.0)))

    def rates(tau: float) -> tuple[float, float]:
        dec, _ = decide(probs, feat_dist, input_dist, cmd, {**th, "pass_confidence": tau})
        return float(np.mean(dec == ABSTAIN)), float(np.sum((labels != cmd) & (dec == cmd)) / at_risk)

    tau = above(0)
    inconclusive, fp_rate = rates(tau)
    if inconclusive > float(policy.get("max_inconclusive", 0.03)):
        # zero validation false passes would cost too many abstentions: meet the target rate instead
        tau = above(int(np.floor(float(policy["false_pass_target"]) * at_risk)))
        inconclusive, fp_rate = rates(tau)
        th["pass_note"] = "pass threshold set by the false-pass target, not by zero validation false passes"
    th["pass_confidence"] = min(tau, 1.0)
    th["validation_inconclusive_rate"] = inconclusive
    th["validation_false_pass_rate"] = fp_rate
    th["validation_wrong_pass_candidates"] = int(len(wrong))
    return th
