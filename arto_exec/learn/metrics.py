"""Evaluation measures, with the safety one first: the false-pass rate.

A false pass is a recording whose true class is not the commanded success (a failure, or a different success)
that the validator reports as the commanded success. Its rate is taken over those recordings, the ones where a
PASS would be wrong; abstentions are never passes.
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

ABSTAIN = -1  # predicted class of an abstention in the arrays below


def confusion_matrix(y_true: Sequence[int], y_pred: Sequence[int], n_classes: int) -> np.ndarray:
    """Rows true class, columns predicted class; abstentions (-1) are left out."""
    cm = np.zeros((n_classes, n_classes), dtype=int)
    for t, p in zip(y_true, y_pred):
        if p != ABSTAIN:
            cm[int(t), int(p)] += 1
    return cm


def per_class_f1(cm: np.ndarray) -> list[float]:
    tp = np.diag(cm).astype(float)
    fp = cm.sum(axis=0) - tp
    fn = cm.sum(axis=1) - tp
    denom = 2 * tp + fp + fn
    return [float(2 * a / d) if d > 0 else 0.0 for a, d in zip(tp, denom)]


def macro_f1(cm: np.ndarray) -> float:
    """Mean F1 over the classes present in the data (true or predicted)."""
    present = (cm.sum(axis=0) + cm.sum(axis=1)) > 0
    f1 = np.array(per_class_f1(cm))
    return float(f1[present].mean()) if present.any() else 0.0


def false_passes(y_true: Sequence[int], y_pred: Sequence[int], commanded: Sequence[int]) -> tuple[int, int]:
    """(false passes, recordings where a pass would be wrong)."""
    t, p, c = (np.asarray(a, dtype=int) for a in (y_true, y_pred, commanded))
    at_risk = t != c
    return int(np.sum(at_risk & (p == c))), int(np.sum(at_risk))


def false_pass_rate(y_true: Sequence[int], y_pred: Sequence[int], commanded: Sequence[int]) -> float:
    fp, n = false_passes(y_true, y_pred, commanded)
    return fp / n if n else 0.0


def evaluation(y_true: Sequence[int], y_pred: Sequence[int], y_raw: Sequence[int], commanded: Sequence[int],
               n_classes: int) -> dict[str, Any]:
    """The ``arto-exec evaluate`` figures. ``y_pred`` has abstentions as -1, ``y_raw`` the network's argmax.

    ``macro_f1`` is the network's own (argmax, every recording: the paper's measure); ``macro_f1_accepted`` is over
    the recordings the validator did not abstain on.
    """
    y_true, y_pred, y_raw = (np.asarray(a, dtype=int) for a in (y_true, y_pred, y_raw))
    cm_raw = confusion_matrix(y_true, y_raw, n_classes)
    cm = confusion_matrix(y_true, y_pred, n_classes)
    fp, at_risk = false_passes(y_true, y_pred, commanded)
    fp_raw, _ = false_passes(y_true, y_raw, commanded)
    n = len(y_true)
    return {
        "n": n,
        "macro_f1": macro_f1(cm_raw),
        "per_class_f1": per_class_f1(cm_raw),
        "confusion_matrix": cm_raw.tolist(),
        "false_pass_rate": fp / at_risk if at_risk else 0.0,
        "false_pass_count": fp,
        "pass_would_be_wrong": at_risk,
        "false_pass_rate_without_abstention": fp_raw / at_risk if at_risk else 0.0,
        "inconclusive_rate": float(np.mean(y_pred == ABSTAIN)) if n else 0.0,
        "macro_f1_accepted": macro_f1(cm),
        "per_class_f1_accepted": per_class_f1(cm),
        "confusion_matrix_accepted": cm.tolist(),
        "accuracy": float(np.mean(y_raw == y_true)) if n else 0.0,
        "accepted_error_rate": float(np.mean(y_pred[y_pred != ABSTAIN] != y_true[y_pred != ABSTAIN]))
        if np.any(y_pred != ABSTAIN) else 0.0,
    }
